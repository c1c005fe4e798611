//! The generated (fitted and moved) phantom is bitwise the same for any thread count: the
//! sparse solves of the fit and of the interior motion are sequential, and the parallel element
//! loops gather in element order. Before, faer's default parallelism followed the ambient
//! rayon pool and the level-2 geometry differed by up to 7e-12 between 1 and 2 threads, which
//! made a whole ML or CC solve differ in its last bits.
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec};

fn geometry_bits_in_a_pool_of(threads: usize, level: usize) -> Vec<u64> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool");
    let mesh = pool.install(|| {
        PhantomSpec::level(PhantomPart::Quarter, level)
            .build(ElementKind::Hermite)
            .expect("the phantom builds")
    });
    mesh.geometry()
        .iter()
        .flat_map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        .collect()
}

#[test]
fn the_level_2_phantom_is_bitwise_the_same_on_one_and_two_threads() {
    let one = geometry_bits_in_a_pool_of(1, 2);
    let two = geometry_bits_in_a_pool_of(2, 2);
    assert_eq!(one.len(), two.len());
    let differing = one.iter().zip(&two).filter(|(a, b)| a != b).count();
    assert_eq!(
        differing,
        0,
        "{differing} of {} geometry values differ",
        one.len()
    );
}
