//! The perturbed plant of one sample, drawn from the simulator's own
//! generator (`aphri_sim::noise::Rng`, xoshiro256++) seeded by the master
//! seed and the sample's index only: a sample is the same plant whichever
//! shard, thread or sample count draws it.

use aphri_sim::mismatch::{LinkMismatch, MismatchSettings};
use aphri_sim::noise::Rng;
use serde::{Deserialize, Serialize};

use super::settings::Perturbation;

/// SplitMix64's increment (the golden ratio, 2^64 / phi).
const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// The seed of sample `index` under `master`: the `index + 1`-th output of
/// SplitMix64 started at `master`, the standard way to seed independent
/// generators from one seed.
pub fn sample_seed(master: u64, index: usize) -> u64 {
    let mut z = master.wrapping_add(GAMMA.wrapping_mul(index as u64 + 1));
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// One sample's plant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Its index (0: the nominal plant when the settings ask for it).
    pub index: usize,
    /// Whether it is the nominal plant (no mismatch, no noise).
    pub nominal: bool,
    /// The seed its draws came from (0 for the nominal plant).
    pub seed: u64,
    /// The `[plant.mismatch]` of the run.
    pub mismatch: MismatchSettings,
    /// The `seed` of the run's measurement noise.
    pub noise_seed: u64,
}

/// Uniform on `[-1, 1)` (up to one ulp: `uniform` is on `(0, 1]`).
fn symmetric(rng: &mut Rng) -> f64 {
    1.0 - 2.0 * rng.uniform()
}

/// The nominal sample `index`.
pub fn nominal(index: usize) -> Sample {
    Sample {
        index,
        nominal: true,
        seed: 0,
        mismatch: MismatchSettings::default(),
        noise_seed: 0,
    }
}

/// Sample `index` under `master`: for every body of `bodies`, in their
/// order, its mass scale, its inertia scale and its three centre-of-mass
/// shift components; then the thrust coefficient scale; then the noise
/// seed. Everything uniform on the settings' symmetric intervals.
pub fn draw(master: u64, index: usize, bodies: &[String], p: &Perturbation) -> Sample {
    let seed = sample_seed(master, index);
    let mut rng = Rng::new(seed);
    let links = bodies
        .iter()
        .map(|name| {
            let mass_scale = 1.0 + p.mass * symmetric(&mut rng);
            let inertia_scale = 1.0 + p.inertia * symmetric(&mut rng);
            let com_shift = [0; 3].map(|_| p.com_shift * symmetric(&mut rng));
            LinkMismatch {
                name: name.clone(),
                mass_scale,
                inertia_scale,
                com_shift,
            }
        })
        .collect();
    let thrust_coefficient_scale = 1.0 + p.thrust_coefficient * symmetric(&mut rng);
    let noise_seed = rng.next_u64();
    Sample {
        index,
        nominal: false,
        seed,
        mismatch: MismatchSettings {
            thrust_coefficient_scale,
            links,
            ..MismatchSettings::default()
        },
        noise_seed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bodies() -> Vec<String> {
        ["base_link", "arm_link_1"].map(String::from).to_vec()
    }

    #[test]
    fn a_sample_depends_on_the_master_seed_and_its_index_only() {
        let p = Perturbation::default();
        let a = draw(7, 3, &bodies(), &p);
        assert_eq!(a, draw(7, 3, &bodies(), &p));
        assert_ne!(a, draw(7, 4, &bodies(), &p));
        assert_ne!(a, draw(8, 3, &bodies(), &p));
        assert_ne!(sample_seed(7, 3), sample_seed(7, 4));
    }

    #[test]
    fn the_draws_stay_in_their_intervals() {
        let p = Perturbation::default();
        for i in 0..200 {
            let s = draw(1, i, &bodies(), &p);
            let m = &s.mismatch;
            assert!((m.thrust_coefficient_scale - 1.0).abs() <= p.thrust_coefficient);
            assert_eq!(m.mass_scale, 1.0);
            for l in &m.links {
                assert!((l.mass_scale - 1.0).abs() <= p.mass);
                assert!((l.inertia_scale - 1.0).abs() <= p.inertia);
                assert!(l.com_shift.iter().all(|c| c.abs() <= p.com_shift));
            }
            m.validate().unwrap();
        }
    }

    #[test]
    fn the_nominal_sample_is_the_nominal_plant() {
        assert!(nominal(0).mismatch.is_nominal());
    }
}
