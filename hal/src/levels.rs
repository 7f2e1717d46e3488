//! Discretised measurements: the low / medium / high states the knowledge network observes, and
//! the cut points that make them from a physical value. Perception reads real frames with them
//! and the simulator labels its ground truth with them, so both speak of the same levels.

use std::fmt;

/// A discretised measurement: the state of an observation node (`Z1..Z3`, `U`) of the network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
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
        self as usize
    }

    /// The level with a state index.
    pub fn from_index(index: usize) -> Option<Self> {
        Self::ALL.get(index).copied()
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

impl fmt::Display for Level {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why two cut points do not make levels.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ThresholdsError {
    /// A cut point is NaN or infinite.
    #[error("thresholds must be finite numbers")]
    NotFinite,
    /// The cut points are in the wrong order.
    #[error("low_max {low_max} is above medium_max {medium_max}")]
    Unordered {
        /// The lower cut point.
        low_max: f64,
        /// The upper cut point.
        medium_max: f64,
    },
}

/// Two cut points: a value below `low_max` is low, below `medium_max` medium, otherwise high.
///
/// With the `serde` feature it reads from `[low_max, medium_max]` (exactly two numbers) or from
/// a table `{ low_max = .., medium_max = .. }` with no other keys, and writes the pair.
#[derive(Debug, Clone, Copy, PartialEq)]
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

    /// The two cut points, lower first.
    pub fn as_pair(&self) -> [f64; 2] {
        [self.low_max, self.medium_max]
    }

    /// Checks that both cut points are finite and ordered.
    pub fn check(&self) -> Result<(), ThresholdsError> {
        if !(self.low_max.is_finite() && self.medium_max.is_finite()) {
            return Err(ThresholdsError::NotFinite);
        }
        if self.low_max > self.medium_max {
            return Err(ThresholdsError::Unordered {
                low_max: self.low_max,
                medium_max: self.medium_max,
            });
        }
        Ok(())
    }
}

/// The cut points of the three rock features (the network's `Z1`, `Z2`, `Z3`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct FeatureThresholds {
    /// Circularity `4 pi A / P^2` of the outline (1 for a disc).
    pub circularity: LevelThresholds,
    /// Area on the ground, square metres.
    pub size_m2: LevelThresholds,
    /// Brightness, the Rec. 601 luma of the albedo (0 black, 1 white; bare ground of the Mars
    /// Lab is about 0.48).
    pub colour: LevelThresholds,
}

impl Default for FeatureThresholds {
    fn default() -> Self {
        Self {
            circularity: LevelThresholds::new(0.72, 0.84),
            size_m2: LevelThresholds::new(3.0e-4, 8.0e-4),
            colour: LevelThresholds::new(0.38, 0.52),
        }
    }
}

impl FeatureThresholds {
    /// The levels of a rock's circularity, area (square metres) and brightness.
    pub fn levels(&self, circularity: f64, size_m2: f64, colour: f64) -> FeatureLevels {
        FeatureLevels {
            circularity: self.circularity.level(circularity),
            size: self.size_m2.level(size_m2),
            colour: self.colour.level(colour),
        }
    }
}

/// The discretised features of a rock: the network's observations `Z1` (circularity), `Z2`
/// (size) and `Z3` (colour).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct FeatureLevels {
    /// `Z1`, the observation of circularity `F1`.
    pub circularity: Level,
    /// `Z2`, the observation of size `F2`.
    pub size: Level,
    /// `Z3`, the observation of colour `F3`.
    pub colour: Level,
}

/// The physical features of a rock before discretisation (the network's `F1`, `F2`, `F3`): the
/// simulator's ground truth and what perception measures, in the same units.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct RockFeatures {
    /// `4 pi A / P^2` of the outline (1 for a disc, smaller for elongated or jagged rocks).
    pub circularity: f64,
    /// Area on the ground, square metres.
    pub area_m2: f64,
    /// Brightness: the Rec. 601 luma of the rock's albedo, 0 (black) to 1 (white).
    pub colour: f64,
}

impl RockFeatures {
    /// The discretised features under the given thresholds.
    pub fn levels(&self, thresholds: &FeatureThresholds) -> FeatureLevels {
        thresholds.levels(self.circularity, self.area_m2, self.colour)
    }
}

impl FeatureLevels {
    /// The levels as `[Z1, Z2, Z3]`.
    pub fn as_array(&self) -> [Level; 3] {
        [self.circularity, self.size, self.colour]
    }
}

#[cfg(feature = "serde")]
mod serde_impl {
    //! Thresholds are written as the pair `[low_max, medium_max]`, the form of every range of
    //! the simulator's file; the named table is read too, so that files written either way load.

    use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
    use serde::ser::{SerializeTuple as _, Serializer};
    use serde::{Deserialize, Serialize};

    use super::LevelThresholds;

    const FIELDS: &[&str] = &["low_max", "medium_max"];

    impl Serialize for LevelThresholds {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let mut t = s.serialize_tuple(2)?;
            t.serialize_element(&self.low_max)?;
            t.serialize_element(&self.medium_max)?;
            t.end()
        }
    }

    struct ThresholdsVisitor;

    impl<'de> Visitor<'de> for ThresholdsVisitor {
        type Value = LevelThresholds;

        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("two numbers [low_max, medium_max] or a table with low_max and medium_max")
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<LevelThresholds, A::Error> {
            let low_max = seq
                .next_element()?
                .ok_or_else(|| de::Error::invalid_length(0, &self))?;
            let medium_max = seq
                .next_element()?
                .ok_or_else(|| de::Error::invalid_length(1, &self))?;
            // A third value would otherwise be dropped without a word.
            let mut found = 2;
            while seq.next_element::<de::IgnoredAny>()?.is_some() {
                found += 1;
            }
            if found != 2 {
                return Err(de::Error::invalid_length(found, &self));
            }
            Ok(LevelThresholds::new(low_max, medium_max))
        }

        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<LevelThresholds, A::Error> {
            let (mut low_max, mut medium_max) = (None, None);
            while let Some(key) = map.next_key::<String>()? {
                let slot = match key.as_str() {
                    "low_max" => &mut low_max,
                    "medium_max" => &mut medium_max,
                    other => return Err(de::Error::unknown_field(other, FIELDS)),
                };
                if slot.is_some() {
                    return Err(de::Error::custom(format_args!("duplicate field `{key}`")));
                }
                *slot = Some(map.next_value()?);
            }
            Ok(LevelThresholds::new(
                low_max.ok_or_else(|| de::Error::missing_field("low_max"))?,
                medium_max.ok_or_else(|| de::Error::missing_field("medium_max"))?,
            ))
        }
    }

    impl<'de> Deserialize<'de> for LevelThresholds {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            d.deserialize_any(ThresholdsVisitor)
        }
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
        assert_eq!(Level::from_index(1), Some(Level::Medium));
        assert_eq!(Level::from_index(3), None);
        assert_eq!(
            LevelThresholds::new(0.9, 0.8).check(),
            Err(ThresholdsError::Unordered {
                low_max: 0.9,
                medium_max: 0.8
            })
        );
        assert_eq!(
            LevelThresholds::new(f64::NAN, 0.8).check(),
            Err(ThresholdsError::NotFinite)
        );
    }

    #[test]
    fn feature_levels_follow_each_features_cut_points() {
        let t = FeatureThresholds::default();
        let l = t.levels(0.80, 2.0e-4, 0.60);
        assert_eq!(l.as_array(), [Level::Medium, Level::Low, Level::High]);
    }
}
