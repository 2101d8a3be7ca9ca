//! A seeded Latin hypercube in the unit cube: n points in d dimensions, each dimension cut
//! into n equal strata and every stratum holding exactly one point, so n draws cover each
//! parameter's interval evenly however many parameters there are.

use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{RngCore, SeedableRng};

/// A uniform number in [0, 1) from the generator's top 53 bits.
fn unit(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// `n` points of `d` coordinates in [0, 1), point-major; the same seed gives the same points.
pub fn latin_hypercube(n: usize, d: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut points = vec![vec![0.0; d]; n];
    for j in 0..d {
        // Fisher-Yates: which stratum each point takes in this dimension.
        let mut strata: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let k = (rng.next_u64() % (i as u64 + 1)) as usize;
            strata.swap(i, k);
        }
        for (i, point) in points.iter_mut().enumerate() {
            point[j] = (strata[i] as f64 + unit(&mut rng)) / n as f64;
        }
    }
    points
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_stratum_holds_one_point_and_the_seed_decides() {
        let p = latin_hypercube(10, 3, 7);
        for j in 0..3 {
            let mut strata: Vec<usize> = p.iter().map(|x| (x[j] * 10.0) as usize).collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..10).collect::<Vec<_>>());
        }
        assert_eq!(p, latin_hypercube(10, 3, 7));
        assert_ne!(p, latin_hypercube(10, 3, 8));
    }
}
