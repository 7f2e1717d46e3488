//! Checks of a Mars Lab configuration: every value in range, the first failure named by its
//! key. The checks run table by table in the order the file lists them.

use super::SimConfig;
use crate::kinds::{LocationType, RockKind};

impl SimConfig {
    /// Checks every value; the error names the offending key.
    pub fn validate(&self) -> Result<(), String> {
        let mut c = Checker::default();
        self.check_site(&mut c);
        self.check_rocks(&mut c);
        self.check_rover(&mut c);
        c.finish()
    }

    /// The arena, its obstacles and its regions.
    fn check_site(&self, c: &mut Checker) {
        let a = &self.arena;
        c.positive("arena.width_m", a.width_m);
        c.positive("arena.height_m", a.height_m);
        c.positive("arena.wall_thickness_m", a.wall_thickness_m);
        if a.width_m > 1000.0 || a.height_m > 1000.0 {
            c.fail("arena: at most 1000 m on a side".to_string());
        }
        let o = &self.obstacles;
        for (i, s) in o.supports.iter().enumerate() {
            c.finite(&format!("obstacles.supports[{i}].x_m"), s.x_m);
            c.finite(&format!("obstacles.supports[{i}].y_m"), s.y_m);
            c.positive(&format!("obstacles.supports[{i}].size_x_m"), s.size_x_m);
            c.positive(&format!("obstacles.supports[{i}].size_y_m"), s.size_y_m);
        }
        c.range("obstacles.large_rock_radius_m", o.large_rock_radius_m);
        c.non_negative("obstacles.clearance_m", o.clearance_m);
        c.positive("obstacles.occupancy_resolution_m", o.occupancy_resolution_m);
        if o.occupancy_resolution_m > 0.0
            && (a.width_m / o.occupancy_resolution_m) * (a.height_m / o.occupancy_resolution_m)
                > 5.0e7
        {
            c.fail(format!(
                "obstacles.occupancy_resolution_m = {}: too many cells",
                o.occupancy_resolution_m
            ));
        }
        if o.large_rocks > 1000 {
            c.fail("obstacles.large_rocks: at most 1000".to_string());
        }
        let r = &self.regions;
        if r.count < 3 || r.count > 1000 {
            c.fail(format!(
                "regions.count = {}: between 3 and 1000 (every type occurs)",
                r.count
            ));
        }
        c.non_negative("regions.boundary_warp_m", r.boundary_warp_m);
        c.positive("regions.grid_m", r.grid_m);
        if r.grid_m > 0.0 {
            let cells = (a.width_m / r.grid_m) * (a.height_m / r.grid_m);
            if cells > 5.0e7 {
                c.fail(format!("regions.grid_m = {}: too many cells", r.grid_m));
            }
        }
    }

    /// The rocks, their kinds, the location types and the UV powder.
    fn check_rocks(&self, c: &mut Checker) {
        let a = &self.arena;
        let k = &self.rocks;
        c.non_negative("rocks.density_per_m2", k.density_per_m2);
        if k.density_per_m2 > 500.0 {
            c.fail("rocks.density_per_m2: at most 500".to_string());
        }
        if k.density_per_m2 * a.width_m * a.height_m > 1.0e6 {
            c.fail("rocks.density_per_m2: at most a million rocks in the arena".to_string());
        }
        c.positive("rocks.grid_m", k.grid_m);
        c.non_negative("rocks.min_gap_m", k.min_gap_m);
        c.probability("rocks.valuable_fraction", k.valuable_fraction);
        let t = &k.thresholds;
        c.range("rocks.thresholds.circularity", t.circularity.as_pair());
        c.range("rocks.thresholds.size_m2", t.size_m2.as_pair());
        c.range("rocks.thresholds.colour", t.colour.as_pair());
        for (name, ranges, lo, hi) in [
            ("rocks.circularity_ranges", &k.circularity_ranges, 0.3, 0.99),
            ("rocks.size_ranges_m2", &k.size_ranges_m2, 1e-6, 0.05),
            ("rocks.colour_ranges", &k.colour_ranges, 0.0, 1.0),
        ] {
            for (i, range) in ranges.iter().enumerate() {
                c.range(&format!("{name}[{i}]"), *range);
                if range[0] < lo || range[1] > hi {
                    c.fail(format!("{name}[{i}] = {range:?}: must lie in [{lo}, {hi}]"));
                }
            }
        }
        for kind in RockKind::ALL {
            let m = self.kinds.get(kind);
            let key = format!("kinds.{}", kind.name());
            c.distribution(&format!("{key}.circularity"), &m.circularity);
            c.distribution(&format!("{key}.size"), &m.size);
            c.distribution(&format!("{key}.colour"), &m.colour);
            for (i, t) in m.tint.iter().enumerate() {
                c.positive(&format!("{key}.tint[{i}]"), *t);
            }
            c.probability(&format!("{key}.grain"), m.grain);
        }
        for location in LocationType::ALL {
            let m = self.locations.get(location);
            let key = format!("locations.{}", location.name());
            let w = m.rock_kinds.as_array();
            if w.iter().any(|v| !(v.is_finite() && *v >= 0.0)) || w.iter().sum::<f64>() <= 0.0 {
                c.fail(format!(
                    "{key}.rock_kinds: weights must be non-negative with a positive sum"
                ));
            }
            c.distribution(&format!("{key}.powder"), &m.powder);
            for (i, v) in m.ground_rgb.iter().enumerate() {
                c.probability(&format!("{key}.ground_rgb[{i}]"), *v);
            }
        }
        let p = &self.powder;
        c.positive("powder.patch_m", p.patch_m);
        if p.patch_m > 0.0 && (a.width_m / p.patch_m) * (a.height_m / p.patch_m) > 1.0e7 {
            c.fail(format!("powder.patch_m = {}: too many patches", p.patch_m));
        }
        for (i, range) in p.quantity_ranges.iter().enumerate() {
            c.range(&format!("powder.quantity_ranges[{i}]"), *range);
            if range[0] < 0.0 || range[1] > 1.0 {
                c.fail(format!("powder.quantity_ranges[{i}]: must lie in [0, 1]"));
            }
        }
        c.probability("powder.max_coverage", p.max_coverage);
    }

    /// The rover, its drive, camera, lighting, lamp, localisation and faults.
    fn check_rover(&self, c: &mut Checker) {
        let v = &self.rover;
        c.positive("rover.length_m", v.length_m);
        c.positive("rover.width_m", v.width_m);
        c.positive("rover.max_speed_mps", v.max_speed_mps);
        c.positive("rover.max_yaw_rate_radps", v.max_yaw_rate_radps);
        c.positive("rover.max_accel_mps2", v.max_accel_mps2);
        c.positive("rover.max_yaw_accel_radps2", v.max_yaw_accel_radps2);
        let s = &self.slip;
        c.range("slip.scale", s.scale);
        c.range("slip.yaw_scale", s.yaw_scale);
        c.non_negative("slip.drift_std", s.drift_std);
        let dt = self.physics.dt_s;
        if !(1e-4..=0.1).contains(&dt) {
            c.fail(format!("physics.dt_s = {dt}: between 0.0001 and 0.1"));
        }
        let m = &self.camera;
        if let Err(e) = m.model.validate("camera") {
            c.fail(e);
        }
        c.non_negative("camera.noise_std", m.noise_std);
        let l = &self.lighting;
        c.finite("lighting.azimuth_deg", l.azimuth_deg);
        if !(5.0..=90.0).contains(&l.elevation_deg) {
            c.fail(format!(
                "lighting.elevation_deg = {}: between 5 and 90",
                l.elevation_deg
            ));
        }
        c.probability("lighting.ambient", l.ambient);
        c.probability("lighting.shadow_factor", l.shadow_factor);
        c.non_negative("lighting.rock_height_ratio", l.rock_height_ratio);
        c.probability("lighting.gain_variation", l.gain_variation);
        c.probability("lighting.gradient", l.gradient);
        c.probability("lighting.vignetting", l.vignetting);
        let u = &self.uv;
        c.probability("uv.ambient", u.ambient);
        for i in 0..3 {
            c.probability(&format!("uv.lamp_rgb[{i}]"), u.lamp_rgb[i]);
            c.probability(&format!("uv.glow_rgb[{i}]"), u.glow_rgb[i]);
        }
        let z = &self.localization;
        c.non_negative("localization.position_std_m", z.position_std_m);
        c.non_negative("localization.heading_std_rad", z.heading_std_rad);
        let f = &self.faults;
        c.probability(
            "faults.dropped_frame_probability",
            f.dropped_frame_probability,
        );
        c.non_negative("faults.frame_timeout_s", f.frame_timeout_s);
        c.probability("faults.uv_failure_probability", f.uv_failure_probability);
        c.probability(
            "faults.localization_jump_probability",
            f.localization_jump_probability,
        );
        c.non_negative("faults.jump_position_std_m", f.jump_position_std_m);
        c.non_negative("faults.jump_heading_std_rad", f.jump_heading_std_rad);
        c.non_negative("faults.jump_duration_s", f.jump_duration_s);
        c.probability("faults.drive_stall_probability", f.drive_stall_probability);
        c.non_negative("faults.stall_duration_s", f.stall_duration_s);
    }
}

/// Collects the first validation failure.
#[derive(Default)]
struct Checker {
    failure: Option<String>,
}

impl Checker {
    fn fail(&mut self, message: String) {
        if self.failure.is_none() {
            self.failure = Some(message);
        }
    }
    fn finite(&mut self, key: &str, v: f64) {
        if !v.is_finite() {
            self.fail(format!("{key} = {v}: must be finite"));
        }
    }
    fn positive(&mut self, key: &str, v: f64) {
        if !(v.is_finite() && v > 0.0) {
            self.fail(format!("{key} = {v}: must be positive"));
        }
    }
    fn non_negative(&mut self, key: &str, v: f64) {
        if !(v.is_finite() && v >= 0.0) {
            self.fail(format!("{key} = {v}: must be non-negative"));
        }
    }
    fn probability(&mut self, key: &str, v: f64) {
        if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
            self.fail(format!("{key} = {v}: must lie in [0, 1]"));
        }
    }
    fn range(&mut self, key: &str, r: [f64; 2]) {
        if !(r[0].is_finite() && r[1].is_finite() && r[0] >= 0.0 && r[0] <= r[1]) {
            self.fail(format!(
                "{key} = {r:?}: must be two finite, non-negative, ascending values"
            ));
        }
    }
    fn distribution(&mut self, key: &str, p: &[f64; 3]) {
        let finite = p.iter().all(|v| v.is_finite() && *v >= 0.0);
        if !finite || (p.iter().sum::<f64>() - 1.0).abs() > 1e-6 {
            self.fail(format!("{key} = {p:?}: must be non-negative and sum to 1"));
        }
    }
    fn finish(self) -> Result<(), String> {
        match self.failure {
            Some(f) => Err(f),
            None => Ok(()),
        }
    }
}
