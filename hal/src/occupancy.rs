//! The a-priori occupancy map a rover is given before a mission (walls, support structures, large
//! rocks): a plain grid, the shape of ROS 2's `nav_msgs/OccupancyGrid` reduced to free/occupied.

use crate::error::HalError;

/// A 2-D grid of occupied and free cells in the world (map) frame.
///
/// Cell `(col, row)` covers `[origin_x_m + col * resolution_m, ... + resolution_m)` along x and
/// `[origin_y_m + row * resolution_m, ... + resolution_m)` along y; rows are stored from the
/// lowest y upwards, as in ROS. Everything outside the grid counts as occupied.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    /// Cell edge length, metres.
    pub resolution_m: f64,
    /// World x of the grid's lower-left corner, metres.
    pub origin_x_m: f64,
    /// World y of the grid's lower-left corner, metres.
    pub origin_y_m: f64,
    /// Number of columns (cells along x).
    pub width: usize,
    /// Number of rows (cells along y).
    pub height: usize,
    /// `width * height` flags, row-major from row 0 (lowest y); `true` is occupied.
    pub occupied: Vec<bool>,
}

impl OccupancyGrid {
    /// A grid whose size, resolution and cell count are checked.
    pub fn new(
        resolution_m: f64,
        origin_x_m: f64,
        origin_y_m: f64,
        width: usize,
        height: usize,
        occupied: Vec<bool>,
    ) -> Result<Self, HalError> {
        let invalid = |detail: String| HalError::InvalidData {
            what: "occupancy grid".to_string(),
            detail,
        };
        if !(resolution_m.is_finite() && resolution_m > 0.0) {
            return Err(invalid(format!(
                "resolution {resolution_m} m is not positive"
            )));
        }
        if !(origin_x_m.is_finite() && origin_y_m.is_finite()) {
            return Err(invalid("non-finite origin".to_string()));
        }
        if width == 0 || height == 0 {
            return Err(invalid(format!("empty grid of {width}x{height} cells")));
        }
        if occupied.len() != width * height {
            return Err(invalid(format!(
                "{} cells for a {width}x{height} grid",
                occupied.len()
            )));
        }
        Ok(Self {
            resolution_m,
            origin_x_m,
            origin_y_m,
            width,
            height,
            occupied,
        })
    }

    /// The cell that contains a world point, if it is on the grid.
    pub fn cell_of(&self, x_m: f64, y_m: f64) -> Option<(usize, usize)> {
        let col = ((x_m - self.origin_x_m) / self.resolution_m).floor();
        let row = ((y_m - self.origin_y_m) / self.resolution_m).floor();
        if !(col.is_finite() && row.is_finite()) || col < 0.0 || row < 0.0 {
            return None;
        }
        let (col, row) = (col as usize, row as usize);
        (col < self.width && row < self.height).then_some((col, row))
    }

    /// The world point at the centre of a cell, metres.
    pub fn cell_centre(&self, col: usize, row: usize) -> (f64, f64) {
        (
            self.origin_x_m + (col as f64 + 0.5) * self.resolution_m,
            self.origin_y_m + (row as f64 + 0.5) * self.resolution_m,
        )
    }

    /// True when the cell is occupied or off the grid.
    pub fn is_occupied(&self, col: usize, row: usize) -> bool {
        if col >= self.width || row >= self.height {
            return true;
        }
        self.occupied
            .get(row * self.width + col)
            .copied()
            .unwrap_or(true)
    }

    /// True when the world point lies in an occupied cell or off the grid.
    pub fn is_occupied_at(&self, x_m: f64, y_m: f64) -> bool {
        match self.cell_of(x_m, y_m) {
            Some((col, row)) => self.is_occupied(col, row),
            None => true,
        }
    }

    /// The fraction of cells that are occupied.
    pub fn occupied_fraction(&self) -> f64 {
        let n = self.occupied.iter().filter(|&&o| o).count();
        n as f64 / self.occupied.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_follow_the_origin_and_rows_grow_with_y() {
        let mut cells = vec![false; 4 * 3];
        cells[2 * 4 + 1] = true; // column 1, row 2
        let grid = OccupancyGrid::new(0.5, -1.0, 0.0, 4, 3, cells).unwrap();
        assert_eq!(grid.cell_of(-0.75, 1.25), Some((0, 2)));
        assert_eq!(grid.cell_of(-0.25, 1.25), Some((1, 2)));
        assert!(grid.is_occupied_at(-0.25, 1.25));
        assert!(!grid.is_occupied_at(-0.25, 0.75));
        assert!(grid.is_occupied_at(1.01, 0.2), "off the grid is occupied");
        assert!(grid.is_occupied_at(-1.01, 0.2));
        assert_eq!(grid.cell_centre(1, 2), (-0.25, 1.25));
        assert!((grid.occupied_fraction() - 1.0 / 12.0).abs() < 1e-12);
    }

    #[test]
    fn bad_grids_are_rejected() {
        assert!(OccupancyGrid::new(0.0, 0.0, 0.0, 1, 1, vec![false]).is_err());
        assert!(OccupancyGrid::new(0.1, f64::NAN, 0.0, 1, 1, vec![false]).is_err());
        assert!(OccupancyGrid::new(0.1, 0.0, 0.0, 2, 1, vec![false]).is_err());
        assert!(OccupancyGrid::new(0.1, 0.0, 0.0, 0, 0, vec![]).is_err());
    }
}
