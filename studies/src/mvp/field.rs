//! The MVP field-data experiment (paper Sec. VII-E): (ground image, NSS count) pairs turned into
//! observations through an example-based terrain classifier and k-means on the counts, shuffled
//! into random grids, and explored by the MVP planners.
//!
//! * Terrain: each class's centre is the mean feature vector (intensity median and spread) of its
//!   labelled images; an image takes the class of the nearest centre. The confusion matrix
//!   `P(label | class)`, from leave-one-out classification of the labelled images (with one count
//!   of smoothing per entry), is the camera model `P(Z_I | T)`.
//! * Water: k-means with three clusters on the counts (ascending: low, medium, high water); a
//!   count takes its nearest centre. The confusion `P(cluster | class)` from the clusters'
//!   Gaussian overlap is the spectrometer model `P(Z_S | W)`. The cluster of a count is also the
//!   cell's water class for scoring, as the field data has no other truth.
//! * Grids: `grid x grid` samples drawn without replacement into random cells. Readings are
//!   fixed per cell (reading a cell twice tells nothing new), and cells are placed at random, so
//!   the spatial kernel is local.

use rand::seq::SliceRandom;
use rand::SeedableRng;

use super::config::MvpConfig;
use super::domain::{MvpError, MvpSetting};
use super::experiment::{check_budgets, MvpDetail, MvpTrial, NSS_READINGS};
use super::mission::{run_mvp_mission, MvpPolicy, MvpPolicyKind};
use super::world::{MvpWorld, CLASSES};
use crate::experiment::{run_trials, Column, Outcome, Study, StudyPlan, TrialKey};
use knowledge::BayesNet;
use planning::belief::KernelConfig;
use planning::{derive_seed, PlanRng};

/// One field sample: image features, the spectrometer count, and the terrain label if known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSample {
    /// Median and inter-quartile range of the image's intensity, in [0, 1].
    pub features: [f64; 2],
    /// The neutron-spectrometer count.
    pub nss_count: f64,
    /// The terrain class, if labelled.
    pub terrain: Option<u8>,
}

/// Why a field data set cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FieldError {
    /// Too few labelled examples of a class.
    #[error("terrain class {class} has {found} labelled images; the classifier needs at least 2")]
    TooFewLabels {
        /// The class.
        class: usize,
        /// Labelled images found.
        found: usize,
    },
    /// Too few samples for a grid.
    #[error("{found} samples cannot fill a {grid}x{grid} grid")]
    TooFewSamples {
        /// Samples available.
        found: usize,
        /// Grid side.
        grid: usize,
    },
    /// A count or feature that is not a finite number.
    #[error("sample {0} has a non-finite count or feature")]
    NonFinite(usize),
    /// A problem of the study setting.
    #[error(transparent)]
    Study(#[from] MvpError),
}

/// The nearest-centre terrain classifier.
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainClassifier {
    /// Class centres in feature space.
    pub centres: [[f64; 2]; CLASSES],
    /// `P(label | class)`, row-major by class.
    pub confusion: [f64; CLASSES * CLASSES],
}

fn nearest(centres: &[[f64; 2]; CLASSES], f: &[f64; 2]) -> u8 {
    let d = |c: &[f64; 2]| (c[0] - f[0]).powi(2) + (c[1] - f[1]).powi(2);
    (0..CLASSES)
        .min_by(|&a, &b| d(&centres[a]).total_cmp(&d(&centres[b])))
        .unwrap_or(0) as u8
}

fn centres_of(samples: &[(usize, [f64; 2], u8)]) -> Result<[[f64; 2]; CLASSES], FieldError> {
    let mut centres = [[0.0; 2]; CLASSES];
    for (class, centre) in centres.iter_mut().enumerate() {
        let members: Vec<&[f64; 2]> = samples
            .iter()
            .filter(|s| usize::from(s.2) == class)
            .map(|s| &s.1)
            .collect();
        if members.is_empty() {
            return Err(FieldError::TooFewLabels { class, found: 0 });
        }
        for k in 0..2 {
            centre[k] = members.iter().map(|m| m[k]).sum::<f64>() / members.len() as f64;
        }
    }
    Ok(centres)
}

impl TerrainClassifier {
    /// Trains on the labelled samples.
    pub fn train(samples: &[FieldSample]) -> Result<Self, FieldError> {
        let labelled: Vec<(usize, [f64; 2], u8)> = samples
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.terrain.map(|t| (i, s.features, t)))
            .collect();
        for class in 0..CLASSES {
            let found = labelled
                .iter()
                .filter(|s| usize::from(s.2) == class)
                .count();
            if found < 2 {
                return Err(FieldError::TooFewLabels { class, found });
            }
        }
        let centres = centres_of(&labelled)?;
        let mut counts = [1.0; CLASSES * CLASSES];
        for (k, s) in labelled.iter().enumerate() {
            let rest: Vec<(usize, [f64; 2], u8)> = labelled
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != k)
                .map(|(_, s)| *s)
                .collect();
            let c = centres_of(&rest)?;
            counts[usize::from(s.2) * CLASSES + usize::from(nearest(&c, &s.1))] += 1.0;
        }
        let mut confusion = counts;
        for row in confusion.chunks_mut(CLASSES) {
            let sum: f64 = row.iter().sum();
            row.iter_mut().for_each(|v| *v /= sum);
        }
        Ok(Self { centres, confusion })
    }

    /// The class label of a feature vector.
    pub fn classify(&self, features: &[f64; 2]) -> u8 {
        nearest(&self.centres, features)
    }
}

/// Three clusters of spectrometer counts.
#[derive(Debug, Clone, PartialEq)]
pub struct NssClusters {
    /// Cluster centres, ascending.
    pub centres: [f64; CLASSES],
    /// Cluster standard deviations.
    pub sd: [f64; CLASSES],
    /// `P(cluster | class)` from the clusters' Gaussian overlap, row-major by class.
    pub confusion: [f64; CLASSES * CLASSES],
}

impl NssClusters {
    /// K-means with three clusters on the counts (initialised at the 1/6, 1/2 and 5/6 quantiles,
    /// iterated to convergence).
    pub fn fit(counts: &[f64]) -> Result<Self, FieldError> {
        if counts.len() < CLASSES {
            return Err(FieldError::TooFewSamples {
                found: counts.len(),
                grid: 0,
            });
        }
        let mut sorted = counts.to_vec();
        sorted.sort_by(f64::total_cmp);
        let q = |f: f64| sorted[((sorted.len() - 1) as f64 * f).round() as usize];
        let mut centres = [q(1.0 / 6.0), q(0.5), q(5.0 / 6.0)];
        let assign = |c: &[f64; CLASSES], x: f64| {
            (0..CLASSES)
                .min_by(|&a, &b| (c[a] - x).abs().total_cmp(&(c[b] - x).abs()))
                .unwrap_or(0)
        };
        for _ in 0..200 {
            let mut sum = [0.0; CLASSES];
            let mut n = [0usize; CLASSES];
            for &x in counts {
                let k = assign(&centres, x);
                sum[k] += x;
                n[k] += 1;
            }
            let mut next = centres;
            for k in 0..CLASSES {
                if n[k] > 0 {
                    next[k] = sum[k] / n[k] as f64;
                }
            }
            if next == centres {
                break;
            }
            centres = next;
        }
        centres.sort_by(f64::total_cmp);
        let mut sd = [0.0; CLASSES];
        for k in 0..CLASSES {
            let members: Vec<f64> = counts
                .iter()
                .copied()
                .filter(|&x| assign(&centres, x) == k)
                .collect();
            let var = members
                .iter()
                .map(|x| (x - centres[k]).powi(2))
                .sum::<f64>()
                / members.len().max(1) as f64;
            sd[k] = var.sqrt().max(1e-6 * (1.0 + centres[k].abs()));
        }
        // P(nearest centre = j | class k) for a count drawn from N(centre_k, sd_k), by quadrature.
        let mut confusion = [0.0; CLASSES * CLASSES];
        for k in 0..CLASSES {
            let steps = 2000;
            for s in 0..steps {
                let z = -5.0 + 10.0 * (s as f64 + 0.5) / steps as f64;
                let w = (-0.5 * z * z).exp();
                let x = centres[k] + z * sd[k];
                confusion[k * CLASSES + assign(&centres, x)] += w;
            }
            let row = &mut confusion[k * CLASSES..(k + 1) * CLASSES];
            let sum: f64 = row.iter().sum();
            row.iter_mut().for_each(|v| *v = (*v / sum).max(1e-3));
            let sum: f64 = row.iter().sum();
            row.iter_mut().for_each(|v| *v /= sum);
        }
        Ok(Self {
            centres,
            sd,
            confusion,
        })
    }

    /// The cluster (water class) of a count.
    pub fn class(&self, count: f64) -> u8 {
        (0..CLASSES)
            .min_by(|&a, &b| {
                (self.centres[a] - count)
                    .abs()
                    .total_cmp(&(self.centres[b] - count).abs())
            })
            .unwrap_or(0) as u8
    }
}

/// The trained observation models and the per-sample readings.
#[derive(Debug, Clone)]
pub struct FieldModel {
    /// The terrain classifier.
    pub classifier: TerrainClassifier,
    /// The count clusters.
    pub clusters: NssClusters,
    /// Per sample: (terrain class, water class, camera reading, spectrometer reading).
    pub cells: Vec<(u8, u8, u8, u8)>,
}

impl FieldModel {
    /// Trains the classifier and the clusters and reads every sample.
    pub fn train(samples: &[FieldSample]) -> Result<Self, FieldError> {
        if let Some(i) = samples
            .iter()
            .position(|s| !(s.nss_count.is_finite() && s.features.iter().all(|f| f.is_finite())))
        {
            return Err(FieldError::NonFinite(i));
        }
        let classifier = TerrainClassifier::train(samples)?;
        let counts: Vec<f64> = samples.iter().map(|s| s.nss_count).collect();
        let clusters = NssClusters::fit(&counts)?;
        let cells = samples
            .iter()
            .map(|s| {
                let label = classifier.classify(&s.features);
                let water = clusters.class(s.nss_count);
                (s.terrain.unwrap_or(label), water, label, water)
            })
            .collect();
        Ok(Self {
            classifier,
            clusters,
            cells,
        })
    }

    /// The robot's network: the MVP network with the trained camera and spectrometer models.
    pub fn network(&self, base: &BayesNet) -> Result<BayesNet, FieldError> {
        let mut net = base.clone();
        let bad = |e: knowledge::BifError| FieldError::Study(MvpError::Network(e.to_string()));
        let zi = net
            .var("ZI")
            .ok_or_else(|| FieldError::Study(MvpError::Network("a variable `ZI`".into())))?;
        let zs = net
            .var("ZS")
            .ok_or_else(|| FieldError::Study(MvpError::Network("a variable `ZS`".into())))?;
        net.set_table(zi, self.classifier.confusion.to_vec())
            .map_err(bad)?;
        net.set_table(zs, self.clusters.confusion.to_vec())
            .map_err(bad)?;
        Ok(net)
    }
}

/// What a field-data study runs.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldStudyPlan {
    /// Side of the random grids, cells (10: 100 samples per grid).
    pub grid: usize,
    /// Random grids.
    pub maps: usize,
    /// Budget of every mission.
    pub budget: u32,
    /// Cost of a spectrometer reading (a move costs 1).
    pub nss_cost: u32,
    /// The policies compared, each on every grid.
    pub policies: Vec<MvpPolicyKind>,
    /// The study's seed.
    pub seed: u64,
}

impl Default for FieldStudyPlan {
    fn default() -> Self {
        Self {
            grid: 10,
            maps: 20,
            budget: 40,
            nss_cost: 5,
            policies: vec![MvpPolicyKind::Mcts, MvpPolicyKind::Lawnmower],
            seed: 1,
        }
    }
}

impl FieldStudyPlan {
    /// The trials it runs: every policy on every grid at its one budget.
    pub fn study_plan(&self) -> StudyPlan<MvpPolicyKind> {
        StudyPlan {
            maps: self.maps,
            budgets: vec![self.budget],
            policies: self.policies.clone(),
            seed: self.seed,
        }
    }
}

/// The columns of the field experiment's `trials.csv`.
pub const FIELD_COLUMNS: &[Column<MvpDetail>] = &[
    Column::Map,
    Column::Policy,
    Column::Budget,
    Column::InfoGain,
    Column::Recognition,
    NSS_READINGS,
];

/// The field-data study: random grids of the samples' readings, explored by the MVP planners.
struct FieldStudy<'a> {
    setting: MvpSetting,
    model: &'a FieldModel,
    grid: usize,
}

impl Study for FieldStudy<'_> {
    type Policy = MvpPolicyKind;
    type Map = MvpWorld;
    type Detail = MvpDetail;
    type Error = FieldError;

    fn check(&self, plan: &StudyPlan<MvpPolicyKind>) -> Result<(), FieldError> {
        Ok(check_budgets(&self.setting, plan)?)
    }

    /// `grid x grid` samples drawn without replacement into random cells.
    fn map(&self, seed: u64, index: usize) -> Result<MvpWorld, FieldError> {
        let cells = &self.model.cells;
        let too_few = FieldError::TooFewSamples {
            found: cells.len(),
            grid: self.grid,
        };
        let mut order: Vec<usize> = (0..cells.len()).collect();
        order.shuffle(&mut PlanRng::seed_from_u64(derive_seed(
            seed,
            &[41, index as u64],
        )));
        order.truncate(self.grid * self.grid);
        let pick = |f: fn(&(u8, u8, u8, u8)) -> u8| order.iter().map(|&i| f(&cells[i])).collect();
        MvpWorld::from_readings(
            self.grid,
            pick(|c| c.0),
            pick(|c| c.1),
            pick(|c| c.2),
            pick(|c| c.3),
        )
        .ok_or(too_few)
    }

    /// Planner seeds follow the policy's place in the plan, and readings are fixed per cell (no
    /// noise), as they always have been, so the field figures stay reproducible.
    fn trial(
        &self,
        world: &MvpWorld,
        key: &TrialKey<MvpPolicyKind>,
    ) -> Result<Outcome<MvpDetail>, FieldError> {
        let belief = self.setting.prior_belief(None, None)?;
        let seed = derive_seed(key.seed, &[42, key.map as u64, key.slot as u64]);
        let mut planner = MvpPolicy::new(key.policy, &self.setting, seed);
        let out = run_mvp_mission(&self.setting, world, belief, key.budget, &mut planner, 0)
            .map_err(MvpError::from)?;
        Ok(out.into())
    }
}

/// Trains the models on the samples, then runs `plan.maps` random grids of them with each
/// policy on the current rayon pool ([`run_trials`]), calling `progress` after every mission.
/// Trials are ordered by grid, then policy.
///
/// # Errors
///
/// Too few samples or labels, a budget that cannot reach the goal, or a mission whose learning
/// failed.
pub fn run_field_study(
    samples: &[FieldSample],
    base: &BayesNet,
    plan: &FieldStudyPlan,
    progress: &(dyn Fn() + Sync),
) -> Result<(FieldModel, Vec<MvpTrial>), FieldError> {
    let grid = plan.grid;
    if samples.len() < grid * grid {
        return Err(FieldError::TooFewSamples {
            found: samples.len(),
            grid,
        });
    }
    let model = FieldModel::train(samples)?;
    let config = MvpConfig {
        grid_cells: grid,
        voronoi_seeds: 1,
        goal: None,
        nss_cost: plan.nss_cost,
        repeat_readings_informative: false,
        kernel: KernelConfig {
            sigma_cells: 1.0,
            cutoff_cells: 0.0,
        },
        ..MvpConfig::default()
    };
    let study = FieldStudy {
        setting: MvpSetting::new(config, model.network(base)?)?,
        model: &model,
        grid,
    };
    let trials = run_trials(&study, &plan.study_plan(), progress)?;
    Ok((model, trials))
}
