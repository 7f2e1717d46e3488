//! Discretisation of measurements into the low / medium / high states of the knowledge network.

use serde::{Deserialize, Serialize};

use crate::error::PerceptionError;

/// A discretised measurement: the state of an observation node (`Z1..Z3`, `U`) of the network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Level {
    /// The lowest state.
    Low,
    /// The middle state.
    Medium,
    /// The highest state.
    High,
}

impl Level {
    /// The three levels in the order of the network's states.
    pub const ALL: [Level; 3] = [Level::Low, Level::Medium, Level::High];

    /// The state index in the network (`low` 0, `medium` 1, `high` 2).
    pub fn index(self) -> usize {
        match self {
            Level::Low => 0,
            Level::Medium => 1,
            Level::High => 2,
        }
    }

    /// The state name in the network.
    pub fn name(self) -> &'static str {
        match self {
            Level::Low => "low",
            Level::Medium => "medium",
            Level::High => "high",
        }
    }
}

impl std::fmt::Display for Level {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Two cut points: a value below `low_max` is low, below `medium_max` medium, otherwise high.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LevelThresholds {
    /// Values strictly below this are low.
    pub low_max: f64,
    /// Values strictly below this (and not low) are medium.
    pub medium_max: f64,
}

impl LevelThresholds {
    /// Thresholds from their two cut points.
    pub const fn new(low_max: f64, medium_max: f64) -> Self {
        Self {
            low_max,
            medium_max,
        }
    }

    /// The level of a value (NaN is low: callers validate their measurements first).
    pub fn level(&self, value: f64) -> Level {
        if value >= self.medium_max {
            Level::High
        } else if value >= self.low_max {
            Level::Medium
        } else {
            Level::Low
        }
    }

    /// Checks that both cut points are finite and ordered; `key` names them in the error.
    pub fn validate(&self, key: &str) -> Result<(), PerceptionError> {
        if !(self.low_max.is_finite() && self.medium_max.is_finite()) {
            return Err(PerceptionError::InvalidConfig {
                key: key.to_string(),
                detail: "thresholds must be finite numbers".to_string(),
            });
        }
        if self.low_max > self.medium_max {
            return Err(PerceptionError::InvalidConfig {
                key: key.to_string(),
                detail: format!(
                    "low_max {} is above medium_max {}",
                    self.low_max, self.medium_max
                ),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cut_points_are_half_open_and_indices_follow_the_network() {
        let t = LevelThresholds::new(0.5, 0.8);
        assert_eq!(t.level(0.4999), Level::Low);
        assert_eq!(t.level(0.5), Level::Medium);
        assert_eq!(t.level(0.7999), Level::Medium);
        assert_eq!(t.level(0.8), Level::High);
        assert_eq!(
            Level::ALL.map(Level::index),
            [0, 1, 2],
            "low, medium, high are the states 0, 1, 2 of Z1..Z3 and U"
        );
        assert!(LevelThresholds::new(0.9, 0.8).validate("x").is_err());
        assert!(LevelThresholds::new(f64::NAN, 0.8).validate("x").is_err());
    }
}
