//! Fill-reducing orderings of a node graph.
//!
//! Nested dissection comes from METIS (vendored by `metis-sys`); for 3D meshes it needs far
//! less fill and work than minimum degree. Orderings are computed on the node graph and
//! expanded to degrees of freedom, which keeps each node's dofs together (supernodes).

/// A symmetric adjacency graph in compressed form (no self loops).
#[derive(Clone, Debug, Default)]
pub struct Graph {
    pub xadj: Vec<usize>,
    pub adjncy: Vec<usize>,
}

impl Graph {
    pub fn num_vertices(&self) -> usize {
        self.xadj.len().saturating_sub(1)
    }
    pub fn neighbours(&self, v: usize) -> &[usize] {
        &self.adjncy[self.xadj[v]..self.xadj[v + 1]]
    }
}

/// Nested-dissection ordering by METIS: returns `new_index[old_vertex]`. Falls back to the
/// identity for graphs METIS cannot take (empty, or too large for 32-bit indices).
#[allow(unsafe_code)]
pub fn nested_dissection(g: &Graph) -> Vec<usize> {
    let n = g.num_vertices();
    let identity: Vec<usize> = (0..n).collect();
    if n < 2 || g.adjncy.len() >= i32::MAX as usize {
        return identity;
    }
    let mut nv = n as i32;
    let mut xadj: Vec<i32> = g.xadj.iter().map(|&v| v as i32).collect();
    let mut adj: Vec<i32> = g.adjncy.iter().map(|&v| v as i32).collect();
    if adj.is_empty() {
        return identity;
    }
    let mut perm = vec![0i32; n];
    let mut iperm = vec![0i32; n];
    // METIS draws its random choices from one process-wide generator: two orderings at once
    // (tests, a server, parallel runs) would take from each other's sequence, and the
    // ordering, hence the last digits of every answer, would depend on timing. One at a time.
    static METIS: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = METIS.lock().unwrap_or_else(|e| e.into_inner());
    // Two separators tried at each level, the better kept: about 1% less fill (and memory)
    // on 3D meshes for a little more ordering time.
    let mut options = vec![0 as metis_sys::idx_t; metis_sys::METIS_NOPTIONS as usize];
    // SAFETY: `options` has the METIS_NOPTIONS entries METIS_SetDefaultOptions fills.
    unsafe { metis_sys::METIS_SetDefaultOptions(options.as_mut_ptr()) };
    options[metis_sys::moptions_et_METIS_OPTION_NSEPS as usize] = 2;
    // SAFETY: the arrays have the sizes METIS_NodeND documents (xadj n+1, adjncy xadj[n],
    // perm and iperm n, options METIS_NOPTIONS); a null vwgt gives unit vertex weights.
    let status = unsafe {
        metis_sys::METIS_NodeND(
            &mut nv,
            xadj.as_mut_ptr(),
            adj.as_mut_ptr(),
            std::ptr::null_mut(),
            options.as_mut_ptr(),
            perm.as_mut_ptr(),
            iperm.as_mut_ptr(),
        )
    };
    if status != metis_sys::rstatus_et_METIS_OK {
        return identity;
    }
    // METIS: row i of the permuted matrix is row perm[i] of the original, so the new index of
    // original vertex v is iperm[v].
    iperm.iter().map(|&v| v as usize).collect()
}

/// Reverse Cuthill-McKee ordering, `new_index[old_vertex]`: breadth-first from a
/// pseudo-peripheral vertex of each component, neighbours by increasing degree, reversed.
/// Gives a small bandwidth, for matrix-vector products on banded storage.
pub fn reverse_cuthill_mckee(g: &Graph) -> Vec<usize> {
    let n = g.num_vertices();
    let degree = |v: usize| g.xadj[v + 1] - g.xadj[v];
    let mut visited = vec![false; n];
    let mut order = Vec::with_capacity(n);
    // Breadth-first levels from `start` over unvisited vertices: (visit order, last level).
    let bfs = |start: usize, visited: &[bool]| {
        let mut seen = visited.to_vec();
        let mut queue = vec![start];
        seen[start] = true;
        let mut head = 0;
        let mut last_level_start = 0;
        while head < queue.len() {
            let level_end = queue.len();
            last_level_start = head;
            while head < level_end {
                let v = queue[head];
                head += 1;
                let mut next: Vec<usize> = g
                    .neighbours(v)
                    .iter()
                    .copied()
                    .filter(|&w| !seen[w])
                    .collect();
                next.sort_by_key(|&w| (degree(w), w));
                for w in next {
                    if !seen[w] {
                        seen[w] = true;
                        queue.push(w);
                    }
                }
            }
        }
        (queue, last_level_start)
    };
    for root in 0..n {
        if visited[root] {
            continue;
        }
        // A pseudo-peripheral start: a vertex of least degree in the last level, twice.
        let mut start = root;
        for _ in 0..2 {
            let (queue, last) = bfs(start, &visited);
            start = *queue[last..]
                .iter()
                .min_by_key(|&&v| (degree(v), v))
                .unwrap_or(&start);
        }
        let (queue, _) = bfs(start, &visited);
        for &v in &queue {
            visited[v] = true;
        }
        order.extend(queue);
    }
    let mut new_index = vec![0; n];
    for (k, &v) in order.iter().rev().enumerate() {
        new_index[v] = k;
    }
    new_index
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 5-point graph of an nx x ny grid numbered along y first (a wide band).
    fn grid(nx: usize, ny: usize) -> Graph {
        let id = |i: usize, j: usize| i * ny + j;
        let mut xadj = vec![0];
        let mut adjncy = Vec::new();
        for i in 0..nx {
            for j in 0..ny {
                if i > 0 {
                    adjncy.push(id(i - 1, j));
                }
                if j > 0 {
                    adjncy.push(id(i, j - 1));
                }
                if j + 1 < ny {
                    adjncy.push(id(i, j + 1));
                }
                if i + 1 < nx {
                    adjncy.push(id(i + 1, j));
                }
                xadj.push(adjncy.len());
            }
        }
        Graph { xadj, adjncy }
    }

    fn bandwidth(g: &Graph, new_index: &[usize]) -> usize {
        (0..g.num_vertices())
            .flat_map(|v| g.neighbours(v).iter().map(move |&w| (v, w)))
            .map(|(v, w)| new_index[v].abs_diff(new_index[w]))
            .max()
            .unwrap_or(0)
    }

    #[test]
    fn reverse_cuthill_mckee_is_a_permutation_with_a_narrow_band() {
        let g = grid(3, 40);
        let identity: Vec<usize> = (0..g.num_vertices()).collect();
        assert_eq!(bandwidth(&g, &identity), 40);
        let rcm = reverse_cuthill_mckee(&g);
        let mut seen = rcm.clone();
        seen.sort_unstable();
        assert_eq!(seen, identity);
        assert!(bandwidth(&g, &rcm) <= 5, "{}", bandwidth(&g, &rcm));
    }
}
