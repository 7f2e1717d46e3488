//! The Fixed baseline (paper Sec. VI-C): a five-stage cycle a scientist might prescribe. Look
//! right, ahead and left with the camera, read UV ahead, then step forward:
//! turn -90 + camera, turn +90 + camera, turn +90 + camera, turn -90 + UV, forward + camera.
//! A stage the budget cannot pay is skipped. Where the forward step would leave the map, the
//! robot turns +90 with the camera instead, so it follows the map's edge.

use super::domain::MarsDomain;
use super::geometry::{MarsAction, Motion, Sensor};
use planning::Planner;

const CYCLE: [MarsAction; 5] = [
    MarsAction {
        motion: Motion::TurnRight90,
        sensor: Sensor::Camera,
    },
    MarsAction {
        motion: Motion::TurnLeft90,
        sensor: Sensor::Camera,
    },
    MarsAction {
        motion: Motion::TurnLeft90,
        sensor: Sensor::Camera,
    },
    MarsAction {
        motion: Motion::TurnRight90,
        sensor: Sensor::Uv,
    },
    MarsAction {
        motion: Motion::Forward,
        sensor: Sensor::Camera,
    },
];

/// The five-stage fixed cycle.
#[derive(Debug, Clone, Default)]
pub struct FixedPlanner {
    stage: usize,
}

impl FixedPlanner {
    /// A fixed planner starting at the first stage.
    pub fn new() -> Self {
        Self::default()
    }
}

impl Planner<MarsDomain<'_>> for FixedPlanner {
    fn plan(&mut self, domain: &MarsDomain<'_>) -> Option<MarsAction> {
        for _ in 0..CYCLE.len() {
            let mut action = CYCLE[self.stage];
            self.stage = (self.stage + 1) % CYCLE.len();
            let mut feasible = Vec::new();
            domain
                .setting
                .feasible_actions(domain.pose, domain.remaining, &mut feasible);
            if action.motion == Motion::Forward && !feasible.contains(&action) {
                action.motion = Motion::TurnLeft90;
            }
            if feasible.contains(&action) {
                return Some(action);
            }
        }
        None
    }
}
