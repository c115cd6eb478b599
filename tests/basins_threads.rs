//! The basin map does not depend on the number of threads.

mod basins_common;

use basins_common::*;

#[test]
fn one_and_two_threads_give_the_same_map() {
    let rk = coexisting();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| full_map(&rk, 48))
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.labels, b.labels);
    assert_eq!(a.steps, b.steps);
    assert_eq!(a.attractors, b.attractors);
    assert_eq!(a.candidates, b.candidates);
}
