//! Registration of detected rocks to the map: a detection's ground position (from the camera
//! model and the localised pose) becomes a location cell and a rock cell; a detection near a rock
//! already known is that rock, so its repeated sightings refine one belief instead of adding rocks.

use std::collections::HashMap;

use studies::mars::CellIndex;

/// Known rocks by location cell, with their world positions.
#[derive(Debug, Clone, Default)]
pub struct RockRegistry {
    by_cell: HashMap<CellIndex, Vec<(u16, f64, f64)>>,
}

/// Where a ground point falls on the map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapPlacement {
    /// Location cell.
    pub cell: CellIndex,
    /// Rock cell within it.
    pub bit: u16,
}

impl RockRegistry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// The number of known rocks.
    pub fn len(&self) -> usize {
        self.by_cell.values().map(Vec::len).sum()
    }

    /// The world positions `(x, y)` of the known rocks, metres, ordered by cell.
    pub fn positions(&self) -> Vec<(f64, f64)> {
        let mut cells: Vec<_> = self.by_cell.iter().collect();
        cells.sort_by_key(|(c, _)| **c);
        cells
            .into_iter()
            .flat_map(|(_, rocks)| rocks.iter().map(|&(_, x, y)| (x, y)))
            .collect()
    }

    /// True when no rock is known.
    pub fn is_empty(&self) -> bool {
        self.by_cell.is_empty()
    }

    /// The placement of a detection at `(x_m, y_m)`: an existing rock within `radius_m` (in this
    /// or a neighbouring cell), or a new one at the rock cell under the point. `place` maps a
    /// world point to its placement (or `None` off the map).
    pub fn register(
        &mut self,
        x_m: f64,
        y_m: f64,
        radius_m: f64,
        grid_width: u32,
        place: impl Fn(f64, f64) -> Option<MapPlacement>,
    ) -> Option<MapPlacement> {
        let here = place(x_m, y_m)?;
        let (cx, cy) = (here.cell.0 % grid_width, here.cell.0 / grid_width);
        let mut best: Option<(f64, MapPlacement)> = None;
        for dy in -1i64..=1 {
            for dx in -1i64..=1 {
                let (nx, ny) = (i64::from(cx) + dx, i64::from(cy) + dy);
                if nx < 0 || ny < 0 || nx >= i64::from(grid_width) {
                    continue;
                }
                let cell = CellIndex((ny * i64::from(grid_width) + nx) as u32);
                for &(bit, rx, ry) in self.by_cell.get(&cell).into_iter().flatten() {
                    let d = (rx - x_m).hypot(ry - y_m);
                    if d <= radius_m && best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, MapPlacement { cell, bit }));
                    }
                }
            }
        }
        if let Some((_, known)) = best {
            return Some(known);
        }
        self.by_cell
            .entry(here.cell)
            .or_default()
            .push((here.bit, x_m, y_m));
        Some(here)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn place(x: f64, y: f64) -> Option<MapPlacement> {
        // 10 x 10 cells of 0.4 m, rock cells of 0.02 m.
        if !(0.0..4.0).contains(&x) || !(0.0..4.0).contains(&y) {
            return None;
        }
        let (cx, cy) = ((x / 0.4) as u32, (y / 0.4) as u32);
        let (bx, by) = (
            ((x - f64::from(cx) * 0.4) / 0.02) as u16,
            ((y - f64::from(cy) * 0.4) / 0.02) as u16,
        );
        Some(MapPlacement {
            cell: CellIndex(cy * 10 + cx),
            bit: by * 20 + bx,
        })
    }

    #[test]
    fn a_second_sighting_nearby_is_the_same_rock_even_across_a_cell_edge() {
        let mut reg = RockRegistry::new();
        let a = reg.register(0.395, 1.0, 0.03, 10, place).unwrap();
        let b = reg.register(0.41, 1.01, 0.03, 10, place).unwrap();
        assert_eq!(a, b);
        assert_eq!(reg.len(), 1);
        let c = reg.register(0.5, 1.0, 0.03, 10, place).unwrap();
        assert_ne!(a, c);
        assert_eq!(reg.len(), 2);
        assert!(reg.register(5.0, 1.0, 0.03, 10, place).is_none());
    }
}
