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
