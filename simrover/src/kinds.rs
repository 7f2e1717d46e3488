//! The discrete kinds of the Mars Lab: location types and rock kinds, in the state order of the
//! Mars knowledge network (`knowledge/networks/mars.bif`). Feature levels are `hal::Level`.

use serde::{Deserialize, Serialize};

/// The geologic type of a location: the network's latent variable `L`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LocationType {
    /// Desert: sandstone-rich, little UV-reflective powder.
    Desert,
    /// Volcanic: basalt-rich, some powder.
    Volcanic,
    /// Riverbed: conglomerate-rich, much powder.
    Riverbed,
}

impl LocationType {
    /// All types, in the network's state order.
    pub const ALL: [LocationType; 3] = [
        LocationType::Desert,
        LocationType::Volcanic,
        LocationType::Riverbed,
    ];

    /// The state index in the network (`desert` 0, `volcanic` 1, `riverbed` 2).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The type with a state index.
    pub fn from_index(index: usize) -> Option<Self> {
        Self::ALL.get(index).copied()
    }

    /// The network's state name.
    pub fn name(self) -> &'static str {
        match self {
            LocationType::Desert => "desert",
            LocationType::Volcanic => "volcanic",
            LocationType::Riverbed => "riverbed",
        }
    }
}

/// The kind of a rock. The first three are the network's rock types `R`; the other two are in
/// the lab but not in the network (the paper's "rocks not explicitly modeled in the BN").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RockKind {
    /// Sandstone: mostly medium circularity, small, light.
    Sandstone,
    /// Basalt: mostly angular (low circularity), medium size, dark.
    Basalt,
    /// Conglomerate: mostly rounded, large, medium brightness.
    Conglomerate,
    /// Quartz (not modelled): angular, small, very light.
    Quartz,
    /// Scoria (not modelled): vesicular, reddish, dark to medium.
    Scoria,
}

impl RockKind {
    /// All kinds: the network's three first, then the unmodelled ones.
    pub const ALL: [RockKind; 5] = [
        RockKind::Sandstone,
        RockKind::Basalt,
        RockKind::Conglomerate,
        RockKind::Quartz,
        RockKind::Scoria,
    ];

    /// Index into [`RockKind::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The state index of `R` in the network, or `None` for a kind the network does not model.
    pub fn network_state(self) -> Option<usize> {
        match self {
            RockKind::Sandstone | RockKind::Basalt | RockKind::Conglomerate => Some(self as usize),
            RockKind::Quartz | RockKind::Scoria => None,
        }
    }

    /// The lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            RockKind::Sandstone => "sandstone",
            RockKind::Basalt => "basalt",
            RockKind::Conglomerate => "conglomerate",
            RockKind::Quartz => "quartz",
            RockKind::Scoria => "scoria",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_follow_the_network_state_order() {
        assert_eq!(LocationType::Riverbed.index(), 2);
        assert_eq!(LocationType::from_index(1), Some(LocationType::Volcanic));
        assert_eq!(RockKind::Conglomerate.network_state(), Some(2));
        assert_eq!(RockKind::Quartz.network_state(), None);
    }
}
