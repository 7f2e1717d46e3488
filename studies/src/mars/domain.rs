//! The Mars study as a planning domain: feasible actions and a simulator that samples
//! observations from the robot's belief (never from ground truth) and tracks the belief they
//! would produce.
//!
//! A simulated sequence samples a hypothetical location type for each cell it touches, from the
//! current belief, once per sequence. A camera action reveals the rock cells of its footprint
//! not seen before (in reality or earlier in the sequence); each holds a rock with the prior
//! density, and each rock found yields an observation combination drawn from `P(Z | L)` at the
//! cell's hypothetical type. A UV action draws `B` from its posterior given the hypothetical type
//! and the cell's earlier readings, then a reading from `P(U | B)`. Rocks already seen in reality
//! are not re-observed in simulation (their features are treated as known; see
//! `docs/decisions/0003-mars-planning-model.md`). Every per-cell structure is an overlay over the
//! real belief, invalidated by bumping a stamp, so a reset costs nothing.

use rand::Rng;

use super::belief::MarsBelief;
use super::config::MarsConfig;
use super::geometry::{Footprints, GridPose, MarsAction, Motion, Sensor};
use super::model::{LogMessage, MarsModel, LOCATION_TYPES};
use super::world::sample_index;
use planning::belief::{entropy, softmax_into, SpatialKernel};
use planning::{InfoDomain, PlanRng};

/// The fixed parts of the Mars study shared by every decision: configuration and compiled tables.
#[derive(Debug, Clone)]
pub struct MarsSetting {
    /// The study's configuration.
    pub config: MarsConfig,
    /// The compiled knowledge network.
    pub model: MarsModel,
    /// Camera footprints per heading.
    pub footprints: Footprints,
    /// The spatial kernel.
    pub kernel: SpatialKernel,
    /// `binomial_cdf[n][k] = P(K <= k)` for `K ~ Binomial(n, rock_density)`.
    binomial_cdf: Vec<Vec<f64>>,
    /// Per `(cell, heading)`, a bit per configured motion that is allowed (all when absent).
    motion_mask: Option<Vec<u8>>,
}

impl MarsSetting {
    /// Builds the setting of a validated configuration.
    pub fn new(config: MarsConfig, model: MarsModel) -> Result<Self, super::config::ConfigError> {
        config.validate()?;
        let footprints = Footprints::new(&config);
        let kernel = SpatialKernel::new(config.kernel).map_err(|e| super::config::ConfigError {
            key: "kernel",
            reason: e.to_string(),
        })?;
        let max_n = config.rock_cells_per_cell.pow(2);
        let p = config.rock_density;
        let binomial_cdf = (0..=max_n)
            .map(|n| {
                if p >= 1.0 {
                    let mut cdf = vec![0.0; n];
                    cdf.push(1.0);
                    return cdf;
                }
                let mut cdf = Vec::new();
                let mut pk = (1.0 - p).powi(n as i32);
                let mut acc = 0.0;
                for k in 0..=n {
                    acc += pk;
                    cdf.push(acc.min(1.0));
                    if acc >= 1.0 - 1e-12 {
                        break;
                    }
                    pk *= (n - k) as f64 / (k + 1) as f64 * p / (1.0 - p);
                }
                cdf
            })
            .collect();
        Ok(Self {
            config,
            model,
            footprints,
            kernel,
            binomial_cdf,
            motion_mask: None,
        })
    }

    /// Removes motions the world forbids (obstacles, valuable rocks): `allowed(pose, motion)` is
    /// asked once for every cell, heading and configured motion, and the answers are kept.
    pub fn restrict_motions(&mut self, allowed: impl Fn(GridPose, Motion) -> bool) {
        let (g, h) = (self.config.grid_cells as i32, self.config.rows() as i32);
        let mut mask = vec![0u8; self.config.cells() * 8];
        for y in 0..h {
            for x in 0..g {
                for heading in 0..8u8 {
                    let pose = GridPose { x, y, heading };
                    let bits = &mut mask[((y * g + x) as usize) * 8 + usize::from(heading)];
                    for (i, &m) in self.config.motions.iter().enumerate() {
                        if allowed(pose, m) {
                            *bits |= 1 << i;
                        }
                    }
                }
            }
        }
        self.motion_mask = Some(mask);
    }

    /// The cells the robot can stand on from `start` by the allowed motions, whatever the budget
    /// (row-major, `true` when reachable).
    pub fn reachable_cells(&self, start: GridPose) -> Vec<bool> {
        let g = self.config.grid_cells as i32;
        let mut pose_seen = vec![false; self.config.cells() * 8];
        let mut cells = vec![false; self.config.cells()];
        if !self.on_map(start) {
            return cells;
        }
        let index = |p: GridPose| ((p.y * g + p.x) as usize) * 8 + usize::from(p.heading % 8);
        let mut stack = vec![start];
        pose_seen[index(start)] = true;
        let mut actions = Vec::new();
        while let Some(pose) = stack.pop() {
            cells[(pose.y * g + pose.x) as usize] = true;
            self.feasible_actions(pose, u32::MAX, &mut actions);
            for a in &actions {
                let next = a.motion.apply(pose);
                if self.on_map(next) && !pose_seen[index(next)] {
                    pose_seen[index(next)] = true;
                    stack.push(next);
                }
            }
        }
        cells
    }

    /// The cell the UV sensor reads from `pose`.
    pub fn uv_cell(&self, pose: GridPose) -> Option<usize> {
        let (dx, dy) = if self.config.uv_reads_footprint {
            self.footprints.centre_cell(pose.heading)
        } else {
            (0, 0)
        };
        let p = GridPose {
            x: pose.x + dx,
            y: pose.y + dy,
            ..pose
        };
        self.on_map(p)
            .then(|| (p.y * self.config.grid_cells as i32 + p.x) as usize)
    }

    /// A fresh belief for this setting.
    pub fn prior_belief(&self) -> MarsBelief {
        MarsBelief::new(
            self.config.grid_cells,
            self.config.rows(),
            self.footprints.words,
            &self.model,
            self.kernel.clone(),
        )
    }

    /// The cost of an action.
    pub fn cost(&self, action: MarsAction) -> u32 {
        match action.sensor {
            Sensor::Camera => self.config.camera_cost,
            Sensor::Uv => self.config.uv_cost,
        }
    }

    /// True when the pose is on the map.
    pub fn on_map(&self, pose: GridPose) -> bool {
        let (g, h) = (self.config.grid_cells as i32, self.config.rows() as i32);
        (0..g).contains(&pose.x) && (0..h).contains(&pose.y)
    }

    /// Appends the feasible actions from `pose` with `remaining` budget.
    pub fn feasible_actions(&self, pose: GridPose, remaining: u32, out: &mut Vec<MarsAction>) {
        out.clear();
        let allowed = match (&self.motion_mask, self.on_map(pose)) {
            (Some(mask), true) => {
                let cell = (pose.y * self.config.grid_cells as i32 + pose.x) as usize;
                mask[cell * 8 + usize::from(pose.heading % 8)]
            }
            (Some(_), false) => 0,
            (None, _) => u8::MAX,
        };
        for (i, &motion) in self.config.motions.iter().enumerate() {
            if allowed & (1 << i) == 0 || !self.on_map(motion.apply(pose)) {
                continue;
            }
            for sensor in [Sensor::Camera, Sensor::Uv] {
                let action = MarsAction { motion, sensor };
                if self.cost(action) <= remaining {
                    out.push(action);
                }
            }
        }
    }

    fn sample_binomial(&self, n: usize, rng: &mut PlanRng) -> usize {
        let cdf = &self.binomial_cdf[n];
        let u: f64 = rng.random();
        cdf.iter().position(|&c| u < c).unwrap_or(cdf.len() - 1)
    }
}

/// The current state of a Mars mission, as a planner sees it.
#[derive(Debug, Clone, Copy)]
pub struct MarsDomain<'a> {
    /// The study's fixed parts.
    pub setting: &'a MarsSetting,
    /// The robot's belief.
    pub belief: &'a MarsBelief,
    /// The robot's pose.
    pub pose: GridPose,
    /// The budget left, in cost units.
    pub remaining: u32,
}

/// Scratch of one simulated sequence.
#[derive(Debug, Clone)]
pub struct MarsSim {
    pose: GridPose,
    remaining: u32,
    stamp: u32,
    cell_stamp: Vec<u32>,
    hypothesis: Vec<u8>,
    seen: Vec<u64>,
    uv_stamp: Vec<u32>,
    uv_lambda: Vec<f64>,
    uv_message: Vec<LogMessage>,
    source_stamp: Vec<u32>,
    source_delta: Vec<LogMessage>,
    sources: Vec<u32>,
    target_stamp: Vec<u32>,
    target_delta: Vec<LogMessage>,
    targets: Vec<u32>,
    target_round: u32,
}

impl MarsDomain<'_> {
    /// Makes sure a cell's overlay belongs to the current sequence; returns its index.
    fn touch(&self, sim: &mut MarsSim, cell: usize, rng: &mut PlanRng) {
        if sim.cell_stamp[cell] == sim.stamp {
            return;
        }
        sim.cell_stamp[cell] = sim.stamp;
        let w = self.setting.footprints.words;
        sim.seen[cell * w..(cell + 1) * w].copy_from_slice(self.belief.seen_mask(cell));
        sim.hypothesis[cell] = sample_index(rng, self.belief.probabilities(cell)) as u8;
    }

    fn add_source(sim: &mut MarsSim, cell: usize, delta: &LogMessage) {
        if sim.source_stamp[cell] != sim.stamp {
            sim.source_stamp[cell] = sim.stamp;
            sim.source_delta[cell] = [0.0; LOCATION_TYPES];
            sim.sources.push(cell as u32);
        }
        for (s, d) in sim.source_delta[cell].iter_mut().zip(delta) {
            *s += d;
        }
    }

    fn simulate_camera(&self, sim: &mut MarsSim, rng: &mut PlanRng) {
        let setting = self.setting;
        let (g, h) = (
            setting.config.grid_cells as i32,
            setting.config.rows() as i32,
        );
        let w = setting.footprints.words;
        let pose = sim.pose;
        for fc in setting.footprints.of(pose.heading) {
            let (x, y) = (pose.x + fc.dx, pose.y + fc.dy);
            if !(0..g).contains(&x) || !(0..h).contains(&y) {
                continue;
            }
            let cell = (y * g + x) as usize;
            self.touch(sim, cell, rng);
            let mut fresh = 0u32;
            for (s, m) in sim.seen[cell * w..(cell + 1) * w].iter_mut().zip(&fc.mask) {
                fresh += (m & !*s).count_ones();
                *s |= m;
            }
            if fresh == 0 {
                continue;
            }
            let rocks = setting.sample_binomial(fresh as usize, rng);
            if rocks == 0 {
                continue;
            }
            let cdf = &setting.model.combo_cdf[usize::from(sim.hypothesis[cell])];
            let mut delta = [0.0; LOCATION_TYPES];
            for _ in 0..rocks {
                let u: f64 = rng.random();
                let combo = cdf.partition_point(|&c| c <= u).min(cdf.len() - 1);
                for (d, m) in delta
                    .iter_mut()
                    .zip(&setting.model.combo_log_message[combo])
                {
                    *d += m;
                }
            }
            Self::add_source(sim, cell, &delta);
        }
    }

    fn simulate_uv(&self, sim: &mut MarsSim, rng: &mut PlanRng) {
        let model = &self.setting.model;
        let Some(cell) = self.setting.uv_cell(sim.pose) else {
            return;
        };
        self.touch(sim, cell, rng);
        let nb = model.nb;
        if sim.uv_stamp[cell] != sim.stamp {
            sim.uv_stamp[cell] = sim.stamp;
            sim.uv_lambda[cell * nb..(cell + 1) * nb].copy_from_slice(self.belief.uv_lambda(cell));
            sim.uv_message[cell] = *self.belief.uv_message(cell);
        }
        let l = usize::from(sim.hypothesis[cell]);
        let lambda = &mut sim.uv_lambda[cell * nb..(cell + 1) * nb];
        let mut post = [0.0f64; 64];
        let mut sum = 0.0;
        for b in 0..nb {
            post[b] = model.uv_given_location[l * nb + b] * lambda[b];
            sum += post[b];
        }
        post[..nb].iter_mut().for_each(|p| *p /= sum);
        let b = sample_index(rng, &post[..nb]);
        let nu = model.nu;
        let u = sample_index(rng, &model.reading_given_uv[b * nu..(b + 1) * nu]);
        for (bi, lam) in lambda.iter_mut().enumerate() {
            *lam *= model.reading_given_uv[bi * nu + u];
        }
        let new = model.uv_log_message(lambda);
        let old = sim.uv_message[cell];
        let mut delta = [0.0; LOCATION_TYPES];
        for (d, (n, o)) in delta.iter_mut().zip(new.iter().zip(&old)) {
            *d = n - o;
        }
        sim.uv_message[cell] = new;
        Self::add_source(sim, cell, &delta);
    }
}

impl InfoDomain for MarsDomain<'_> {
    type Action = MarsAction;
    type Sim = MarsSim;

    fn new_sim(&self) -> MarsSim {
        let cells = self.setting.config.cells();
        let w = self.setting.footprints.words;
        MarsSim {
            pose: self.pose,
            remaining: self.remaining,
            stamp: 1,
            cell_stamp: vec![0; cells],
            hypothesis: vec![0; cells],
            seen: vec![0; cells * w],
            uv_stamp: vec![0; cells],
            uv_lambda: vec![1.0; cells * self.setting.model.nb],
            uv_message: vec![[0.0; LOCATION_TYPES]; cells],
            source_stamp: vec![0; cells],
            source_delta: vec![[0.0; LOCATION_TYPES]; cells],
            sources: Vec::new(),
            target_stamp: vec![0; cells],
            target_delta: vec![[0.0; LOCATION_TYPES]; cells],
            targets: Vec::new(),
            target_round: 0,
        }
    }

    fn reset(&self, sim: &mut MarsSim) {
        sim.pose = self.pose;
        sim.remaining = self.remaining;
        sim.sources.clear();
        sim.stamp = sim.stamp.wrapping_add(1);
        if sim.stamp == 0 {
            // After 2^32 sequences the stamps wrap: clear them once.
            sim.cell_stamp.fill(0);
            sim.uv_stamp.fill(0);
            sim.source_stamp.fill(0);
            sim.stamp = 1;
        }
    }

    fn feasible(&self, sim: &MarsSim, out: &mut Vec<MarsAction>) {
        self.setting.feasible_actions(sim.pose, sim.remaining, out);
    }

    fn step(&self, sim: &mut MarsSim, action: MarsAction, rng: &mut PlanRng) {
        let cost = self.setting.cost(action);
        let next = action.motion.apply(sim.pose);
        if cost > sim.remaining || !self.setting.on_map(next) {
            return;
        }
        sim.pose = next;
        sim.remaining -= cost;
        match action.sensor {
            Sensor::Camera => self.simulate_camera(sim, rng),
            Sensor::Uv => self.simulate_uv(sim, rng),
        }
    }

    fn gain(&self, sim: &mut MarsSim) -> f64 {
        let g = self.setting.config.grid_cells as i32;
        let h = self.setting.config.rows() as i32;
        sim.target_round = sim.target_round.wrapping_add(1);
        if sim.target_round == 0 {
            sim.target_stamp.fill(0);
            sim.target_round = 1;
        }
        let round = sim.target_round;
        sim.targets.clear();
        for i in 0..sim.sources.len() {
            let cell = sim.sources[i] as usize;
            let delta = sim.source_delta[cell];
            let (cx, cy) = ((cell as i32) % g, (cell as i32) / g);
            for &(dx, dy, w) in self.setting.kernel.offsets() {
                let (x, y) = (cx + dx, cy + dy);
                if !(0..g).contains(&x) || !(0..h).contains(&y) {
                    continue;
                }
                let t = (y * g + x) as usize;
                if sim.target_stamp[t] != round {
                    sim.target_stamp[t] = round;
                    sim.target_delta[t] = [0.0; LOCATION_TYPES];
                    sim.targets.push(t as u32);
                }
                for (a, d) in sim.target_delta[t].iter_mut().zip(&delta) {
                    *a += w * d;
                }
            }
        }
        let prior = self.belief.log_prior();
        let mut gain = 0.0;
        let mut probs = [0.0; LOCATION_TYPES];
        for &t in &sim.targets {
            let t = t as usize;
            let acc = self.belief.log_evidence(t);
            let mut logits = [0.0; LOCATION_TYPES];
            for k in 0..LOCATION_TYPES {
                logits[k] = prior[k] + acc[k] + sim.target_delta[t][k];
            }
            softmax_into(&logits, &mut probs);
            gain += self.belief.cell_entropy(t) - entropy(&probs);
        }
        gain
    }

    fn cost(&self, action: MarsAction) -> f64 {
        f64::from(self.setting.cost(action))
    }

    fn entropy(&self) -> f64 {
        self.belief.total_entropy()
    }
}
