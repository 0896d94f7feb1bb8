//! The mid-sagittal profile: skin in front of bone everywhere on the face.

use maxillo_face::anatomy::{ray_crossing, Head, HeadParams};

#[test]
fn profile_skin_is_in_front_of_bone() {
    let head = Head::new(HeadParams::default()).unwrap();
    let front = |f: &dyn Fn([f64; 3]) -> f64, z: f64| {
        ray_crossing(f, [0.0, -300.0, z], [0.0, 1.0, 0.0], 400.0, false).map(|t| t - 300.0)
    };
    let mut z = 30.0;
    while z > -130.0 {
        let b = front(&|p| head.bone_sdf(p), z);
        let s = front(&|p| head.skin_sdf(p), z);
        println!("z {z:7.1}  bone y {b:?}  skin y {s:?}");
        if let (Some(b), Some(s)) = (b, s) {
            assert!(s < b, "skin behind bone at z = {z}");
        }
        z -= 2.0;
    }
}
