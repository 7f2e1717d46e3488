//! The Lawnmower baseline of the MVP study (paper Sec. VII-D): a back-and-forth coverage path
//! from start to goal that uses a fixed share of the budget (50%), with the rest spent on
//! neutron-spectrometer readings at uniform intervals along it.
//!
//! Construction. Lanes are columns between the start's and the goal's, evenly spaced, swept back
//! and forth between the start's row and a row `height` cells towards the goal's side; after the
//! last lane the path goes straight to the goal. Of all lane counts and heights, the planner takes
//! the longest path that fits the path share (ties to more lanes); the direct path is the
//! fallback, and it always fits the budget since the budget reaches the goal. Readings: the rest of the budget buys `k` readings,
//! made at path positions `round((i + 0.5) * L / k)`, `i = 0..k`, of a path of `L` moves.

use std::collections::VecDeque;

use super::domain::{Direction, MvpAction, MvpDomain, MvpSetting};
use planning::Planner;

/// Moves from one cell to another, x first then y.
fn manhattan_moves(from: (i32, i32), to: (i32, i32), out: &mut Vec<Direction>) {
    let (mut x, mut y) = from;
    while x != to.0 {
        out.push(if to.0 > x {
            Direction::East
        } else {
            Direction::West
        });
        x += (to.0 - x).signum();
    }
    while y != to.1 {
        out.push(if to.1 > y {
            Direction::North
        } else {
            Direction::South
        });
        y += (to.1 - y).signum();
    }
}

/// The move sequence of a serpentine with `lanes` lanes of height `height` (cells), from the
/// start to the goal.
fn serpentine(setting: &MvpSetting, lanes: usize, height: i32) -> Vec<Direction> {
    let g = setting.config.grid_cells as i32;
    let start = setting.config.start.map(|v| v as i32);
    let goal = setting.config.goal_cell().map(|v| v as i32);
    // Lanes sweep from the start's row towards the goal's side of the map.
    let toward = if goal[1] > start[1] || (goal[1] == start[1] && start[1] < g / 2) {
        1
    } else {
        -1
    };
    let near = start[1];
    let far = (near + toward * height).clamp(0, g - 1);
    let mut moves = Vec::new();
    let mut pos = (start[0], start[1]);
    let span = goal[0] - start[0];
    for k in 0..lanes {
        let x = if lanes == 1 {
            start[0]
        } else {
            start[0] + (span * k as i32) / (lanes as i32 - 1)
        };
        let y_end = if k % 2 == 0 { far } else { near };
        manhattan_moves(pos, (x, pos.1), &mut moves);
        manhattan_moves((x, pos.1), (x, y_end), &mut moves);
        pos = (x, y_end);
    }
    manhattan_moves(pos, (goal[0], goal[1]), &mut moves);
    moves
}

/// The lawnmower plan of a budget: the move sequence and after which moves to read the NSS.
pub fn lawnmower_plan(setting: &MvpSetting, budget: u32) -> VecDeque<MvpAction> {
    let path_budget = (f64::from(budget) * setting.config.lawnmower_path_share).floor() as u32;
    let max_lanes = setting.config.start[0].abs_diff(setting.config.goal_cell()[0]) + 1;
    let g = setting.config.grid_cells as i32;
    let move_cost = setting.config.move_cost;
    // The longest serpentine that fits the path share covers the most ground; among equally
    // long ones, more lanes spread it wider.
    let mut moves = serpentine(setting, 0, 0);
    for lanes in 1..=max_lanes {
        for height in 1..g {
            let candidate = serpentine(setting, lanes, height);
            let cost = candidate.len() as u32 * move_cost;
            if cost <= path_budget && candidate.len() >= moves.len() {
                moves = candidate;
            }
        }
    }
    let path_cost = moves.len() as u32 * move_cost;
    let readings = (budget.saturating_sub(path_cost) / setting.config.nss_cost) as usize;
    let l = moves.len();
    let mut read_after: Vec<usize> = (0..readings)
        .map(|i| (((i as f64 + 0.5) * l as f64 / readings as f64).round() as usize).min(l))
        .collect();
    read_after.sort_unstable();
    let mut plan = VecDeque::new();
    let mut next_reading = 0;
    for (step, mv) in moves.iter().map(Some).chain([None]).enumerate() {
        while next_reading < read_after.len() && read_after[next_reading] == step {
            plan.push_back(MvpAction::Nss);
            next_reading += 1;
        }
        if let Some(&mv) = mv {
            plan.push_back(MvpAction::Move(mv));
        }
    }
    plan
}

/// Follows a lawnmower plan made for the mission's budget at its first decision.
#[derive(Debug, Clone, Default)]
pub struct LawnmowerPlanner {
    plan: Option<VecDeque<MvpAction>>,
}

impl LawnmowerPlanner {
    /// A lawnmower that plans at its first decision.
    pub fn new() -> Self {
        Self::default()
    }
}

impl Planner<MvpDomain<'_>> for LawnmowerPlanner {
    fn plan(&mut self, domain: &MvpDomain<'_>) -> Option<MvpAction> {
        let plan = self
            .plan
            .get_or_insert_with(|| lawnmower_plan(domain.setting, domain.remaining));
        let mut feasible = Vec::new();
        domain
            .setting
            .feasible_actions(domain.cell, domain.remaining, &mut feasible);
        // The plan fits the budget by construction; never propose what feasibility forbids.
        while let Some(action) = plan.pop_front() {
            if feasible.contains(&action) {
                return Some(action);
            }
        }
        None
    }
}
