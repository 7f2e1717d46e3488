//! Camera frames and the geometry of the arm camera's view of the ground.

use crate::error::HalError;
use crate::geometry::Pose2;

/// How the bytes of a frame encode its pixels (the ROS 2 `sensor_msgs/Image` encodings we use).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PixelEncoding {
    /// Three bytes per pixel: red, green, blue.
    Rgb8,
    /// Three bytes per pixel: blue, green, red.
    Bgr8,
    /// One byte per pixel: intensity.
    Mono8,
}

impl PixelEncoding {
    /// Bytes per pixel.
    pub fn channels(self) -> usize {
        match self {
            PixelEncoding::Rgb8 | PixelEncoding::Bgr8 => 3,
            PixelEncoding::Mono8 => 1,
        }
    }

    /// The ROS 2 name of the encoding.
    pub fn ros_name(self) -> &'static str {
        match self {
            PixelEncoding::Rgb8 => "rgb8",
            PixelEncoding::Bgr8 => "bgr8",
            PixelEncoding::Mono8 => "mono8",
        }
    }

    /// Parses a ROS 2 encoding name.
    pub fn from_ros_name(name: &str) -> Option<Self> {
        match name {
            "rgb8" => Some(PixelEncoding::Rgb8),
            "bgr8" => Some(PixelEncoding::Bgr8),
            "mono8" => Some(PixelEncoding::Mono8),
            _ => None,
        }
    }
}

/// The most bytes an image in rows may hold wherever no smaller limit is configured (recorded
/// logs): four bytes per pixel of the largest camera the executive takes, 64 MiB.
pub const MAX_IMAGE_BYTES: usize = MAX_CAMERA_SIDE as usize * MAX_CAMERA_SIDE as usize * 4;

/// An image laid out in rows of `step` bytes (`sensor_msgs/msg/Image`): what the ROS 2 backend
/// receives and what a recorded log holds, checked and packed into a [`Frame`] one way for both.
#[derive(Debug, Clone, Copy)]
pub struct RowImage<'a> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The ROS encoding name (`rgb8`, `bgr8` or `mono8`).
    pub encoding: &'a str,
    /// Bytes from the start of one row to the next (a row and its padding).
    pub step: u32,
    /// `step * height` bytes.
    pub data: &'a [u8],
}

impl RowImage<'_> {
    /// Checks the layout against the data without decoding it: a known encoding, a non-empty
    /// size, `step` at least a row, data of exactly `step * height` bytes and no more than
    /// `max_bytes`. On success, the encoding; on failure, what is wrong, for a person.
    pub fn check(&self, max_bytes: usize) -> Result<PixelEncoding, String> {
        let encoding = PixelEncoding::from_ros_name(self.encoding).ok_or_else(|| {
            format!(
                "unknown encoding `{}` (rgb8, bgr8 and mono8 are read)",
                self.encoding
            )
        })?;
        if self.width == 0 || self.height == 0 {
            return Err(format!(
                "empty image of {} x {} pixels",
                self.width, self.height
            ));
        }
        // In u64: a 32-bit host must not wrap a header that lies about its size.
        let row = u64::from(self.width) * encoding.channels() as u64;
        let expected = u64::from(self.step) * u64::from(self.height);
        let limit = max_bytes as u64;
        let len = self.data.len() as u64;
        if len > limit || expected > limit {
            return Err(format!(
                "{} bytes is over the limit of {max_bytes}",
                len.max(expected)
            ));
        }
        if len != expected {
            return Err(format!(
                "{len} bytes of data for step {} x height {} = {expected}",
                self.step, self.height
            ));
        }
        if u64::from(self.step) < row {
            return Err(format!(
                "step {} is shorter than a row of {row} bytes",
                self.step
            ));
        }
        Ok(encoding)
    }

    /// The image as a frame stamped `stamp_s`, row padding removed, once [`RowImage::check`]
    /// accepts it.
    pub fn to_frame(&self, stamp_s: f64, max_bytes: usize) -> Result<Frame, String> {
        let encoding = self.check(max_bytes)?;
        let row = self.width as usize * encoding.channels();
        let data = if self.step as usize == row {
            self.data.to_vec()
        } else {
            self.data
                .chunks_exact(self.step as usize)
                .flat_map(|r| &r[..row])
                .copied()
                .collect()
        };
        Frame::new(stamp_s, self.width, self.height, encoding, data).map_err(|e| match e {
            HalError::InvalidData { detail, .. } => detail,
            other => other.to_string(),
        })
    }
}

/// One image from a camera. Rows are stored top to bottom, tightly packed.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Capture time, seconds on the rover's clock.
    pub stamp_s: f64,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixel encoding.
    pub encoding: PixelEncoding,
    /// `width * height * channels` bytes.
    pub data: Vec<u8>,
}

impl Frame {
    /// A frame whose data length is checked against its size and encoding.
    pub fn new(
        stamp_s: f64,
        width: u32,
        height: u32,
        encoding: PixelEncoding,
        data: Vec<u8>,
    ) -> Result<Self, HalError> {
        let expected = width as usize * height as usize * encoding.channels();
        if width == 0 || height == 0 {
            return Err(HalError::InvalidData {
                what: "frame".to_string(),
                detail: format!("empty frame of {width}x{height} pixels"),
            });
        }
        if data.len() != expected {
            return Err(HalError::InvalidData {
                what: "frame".to_string(),
                detail: format!(
                    "{} bytes for a {width}x{height} {} frame, expected {expected}",
                    data.len(),
                    encoding.ros_name()
                ),
            });
        }
        if !stamp_s.is_finite() {
            return Err(HalError::InvalidData {
                what: "frame".to_string(),
                detail: "non-finite time stamp".to_string(),
            });
        }
        Ok(Self {
            stamp_s,
            width,
            height,
            encoding,
            data,
        })
    }

    /// The red, green and blue values of a pixel (intensity repeated for `Mono8`).
    pub fn rgb(&self, u: u32, v: u32) -> Option<[u8; 3]> {
        if u >= self.width || v >= self.height {
            return None;
        }
        let c = self.encoding.channels();
        let i = (v as usize * self.width as usize + u as usize) * c;
        let px = self.data.get(i..i + c)?;
        Some(match self.encoding {
            PixelEncoding::Rgb8 => [px[0], px[1], px[2]],
            PixelEncoding::Bgr8 => [px[2], px[1], px[0]],
            PixelEncoding::Mono8 => [px[0], px[0], px[0]],
        })
    }
}

/// The arm camera looking straight down at the ground: a pinhole camera at a fixed height,
/// reduced to what perception and registration need.
///
/// Image axes: `u` grows to the right, `v` downwards. The camera is mounted so that the top of
/// the image points along the rover's +x (forward) and the left of the image along +y (left).
///
/// With the `serde` feature it is the `[ros2.camera]` table of a rover file and the geometry
/// part of the simulator's `[camera]`: missing keys take the default, unknown keys are errors.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct CameraModel {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Ground sampling distance: metres of ground per pixel.
    pub ground_sampling_m: f64,
    /// Position of the footprint centre in the rover's body frame, metres forward.
    pub centre_x_m: f64,
    /// Position of the footprint centre in the rover's body frame, metres left.
    pub centre_y_m: f64,
}

impl Default for CameraModel {
    /// The Continuum rover's arm camera: 800 x 600 pixels at 0.5 mm of ground per pixel (a
    /// footprint 0.40 m across and 0.30 m long) centred 0.5 m ahead of the rover centre
    /// (`docs/decisions/0013-the-arm-cameras-footprint.md`).
    fn default() -> Self {
        Self {
            width: 800,
            height: 600,
            ground_sampling_m: 0.0005,
            centre_x_m: 0.5,
            centre_y_m: 0.0,
        }
    }
}

/// The most pixels along either side of a camera model (4096).
pub const MAX_CAMERA_SIDE: u32 = 4096;

impl CameraModel {
    /// Checks the geometry: 1 to [`MAX_CAMERA_SIDE`] pixels a side, a positive finite ground
    /// sampling and a finite footprint centre. The error names the key under `table` (for
    /// example `ros2.camera.ground_sampling_m`) and says why.
    pub fn validate(&self, table: &str) -> Result<(), String> {
        let side = 1..=MAX_CAMERA_SIDE;
        if !side.contains(&self.width) || !side.contains(&self.height) {
            return Err(format!(
                "{table}: {}x{} pixels, each side between 1 and {MAX_CAMERA_SIDE}",
                self.width, self.height
            ));
        }
        if !(self.ground_sampling_m.is_finite() && self.ground_sampling_m > 0.0) {
            return Err(format!(
                "{table}.ground_sampling_m: {} is not a positive number",
                self.ground_sampling_m
            ));
        }
        for (key, v) in [
            ("centre_x_m", self.centre_x_m),
            ("centre_y_m", self.centre_y_m),
        ] {
            if !v.is_finite() {
                return Err(format!("{table}.{key}: {v} is not a finite number"));
            }
        }
        Ok(())
    }

    /// Footprint size on the ground: (along x, along y), metres.
    pub fn footprint_m(&self) -> (f64, f64) {
        (
            f64::from(self.height) * self.ground_sampling_m,
            f64::from(self.width) * self.ground_sampling_m,
        )
    }

    /// The ground point under a pixel (pixel centres at `+0.5`), in the body frame.
    pub fn pixel_to_body(&self, u: f64, v: f64) -> (f64, f64) {
        let g = self.ground_sampling_m;
        (
            self.centre_x_m + (f64::from(self.height) / 2.0 - v) * g,
            self.centre_y_m + (f64::from(self.width) / 2.0 - u) * g,
        )
    }

    /// The pixel over a body-frame ground point (the inverse of [`Self::pixel_to_body`]).
    pub fn body_to_pixel(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        let g = self.ground_sampling_m;
        (
            f64::from(self.width) / 2.0 - (y_m - self.centre_y_m) / g,
            f64::from(self.height) / 2.0 - (x_m - self.centre_x_m) / g,
        )
    }

    /// The ground point under a pixel, in the world frame, for a rover at `pose`.
    pub fn pixel_to_world(&self, pose: Pose2, u: f64, v: f64) -> (f64, f64) {
        let (bx, by) = self.pixel_to_body(u, v);
        body_to_world(pose, bx, by)
    }

    /// The pixel over a world-frame ground point, for a rover at `pose`.
    pub fn world_to_pixel(&self, pose: Pose2, x_m: f64, y_m: f64) -> (f64, f64) {
        let (dx, dy) = (x_m - pose.x_m, y_m - pose.y_m);
        let (s, c) = pose.theta_rad.sin_cos();
        self.body_to_pixel(c * dx + s * dy, -s * dx + c * dy)
    }
}

/// A body-frame point in the world frame for a rover at `pose`.
pub fn body_to_world(pose: Pose2, x_m: f64, y_m: f64) -> (f64, f64) {
    let (s, c) = pose.theta_rad.sin_cos();
    (pose.x_m + c * x_m - s * y_m, pose.y_m + s * x_m + c * y_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_image_in_rows_is_packed_and_every_lie_of_its_header_refused() {
        // 2 x 2 rgb8 in rows of 8 bytes: 6 of pixels and 2 of padding.
        let data: Vec<u8> = (0..16).collect();
        let rows = |encoding, step, data: &[u8]| {
            RowImage {
                width: 2,
                height: 2,
                encoding,
                step,
                data,
            }
            .to_frame(1.0, 64)
        };
        let frame = rows("rgb8", 8, &data).unwrap();
        assert_eq!(frame.data, [0, 1, 2, 3, 4, 5, 8, 9, 10, 11, 12, 13]);
        assert_eq!(rows("mono8", 2, &data[..4]).unwrap().data, [0, 1, 2, 3]);
        assert!(rows("yuv422", 8, &data)
            .unwrap_err()
            .contains("unknown encoding"));
        assert!(rows("rgb8", 4, &data[..8])
            .unwrap_err()
            .contains("shorter than a row"));
        assert!(rows("rgb8", 8, &data[..15])
            .unwrap_err()
            .contains("15 bytes of data"));
        assert!(rows("rgb8", 40, &[0; 80])
            .unwrap_err()
            .contains("over the limit of 64"));
        let empty = RowImage {
            width: 0,
            height: 2,
            encoding: "rgb8",
            step: 0,
            data: &[],
        };
        assert!(empty.check(64).unwrap_err().contains("empty image"));
        // A header whose step times height wraps 32 bits is refused, not wrapped.
        let huge = RowImage {
            width: 1,
            height: u32::MAX,
            encoding: "mono8",
            step: u32::MAX,
            data: &[0; 4],
        };
        assert!(huge
            .check(MAX_IMAGE_BYTES)
            .unwrap_err()
            .contains("over the limit"));
    }

    #[test]
    fn a_camera_model_is_checked_under_its_table_with_the_key_named() {
        assert_eq!(CameraModel::default().validate("camera"), Ok(()));
        let bad = |f: fn(&mut CameraModel)| {
            let mut c = CameraModel::default();
            f(&mut c);
            c.validate("ros2.camera").unwrap_err()
        };
        assert!(bad(|c| c.width = 0).starts_with("ros2.camera: 0x600 pixels"));
        assert!(bad(|c| c.height = MAX_CAMERA_SIDE + 1).contains("between 1 and 4096"));
        assert!(bad(|c| c.ground_sampling_m = 0.0).starts_with("ros2.camera.ground_sampling_m: 0"));
        assert!(bad(|c| c.ground_sampling_m = f64::NAN).contains("ground_sampling_m"));
        assert!(bad(|c| c.centre_x_m = f64::INFINITY).starts_with("ros2.camera.centre_x_m: inf"));
        assert!(bad(|c| c.centre_y_m = f64::NAN).starts_with("ros2.camera.centre_y_m: NaN"));
    }

    fn camera() -> CameraModel {
        CameraModel {
            width: 640,
            height: 480,
            ground_sampling_m: 0.001,
            centre_x_m: 0.6,
            centre_y_m: 0.0,
        }
    }

    #[test]
    fn frame_length_is_checked() {
        assert!(Frame::new(0.0, 4, 2, PixelEncoding::Rgb8, vec![0; 24]).is_ok());
        let err = Frame::new(0.0, 4, 2, PixelEncoding::Rgb8, vec![0; 23]).unwrap_err();
        assert!(err.to_string().contains("23 bytes"), "{err}");
        assert!(Frame::new(0.0, 0, 2, PixelEncoding::Mono8, vec![]).is_err());
        let f = Frame::new(0.0, 2, 1, PixelEncoding::Bgr8, vec![1, 2, 3, 4, 5, 6]).unwrap();
        assert_eq!(f.rgb(1, 0), Some([6, 5, 4]));
        assert_eq!(f.rgb(2, 0), None);
    }

    #[test]
    fn image_centre_is_the_footprint_centre_and_axes_follow_rep103() {
        let cam = camera();
        assert_eq!(cam.pixel_to_body(320.0, 240.0), (0.6, 0.0));
        // The top of the image is farther forward, the left of the image is to the left.
        let (x_top, _) = cam.pixel_to_body(320.0, 0.0);
        let (_, y_left) = cam.pixel_to_body(0.0, 240.0);
        assert!((x_top - 0.84).abs() < 1e-12 && (y_left - 0.32).abs() < 1e-12);
    }

    #[test]
    fn world_projection_round_trips_for_a_turned_rover() {
        let cam = camera();
        let pose = Pose2::new(2.0, -1.0, std::f64::consts::FRAC_PI_2);
        // Facing +y: the footprint centre is 0.6 m along +y from the rover.
        let (wx, wy) = cam.pixel_to_world(pose, 320.0, 240.0);
        assert!((wx - 2.0).abs() < 1e-12 && (wy + 0.4).abs() < 1e-12);
        let (u, v) = cam.world_to_pixel(pose, wx + 0.05, wy);
        // +x in the world is to the rover's right: to the right in the image.
        assert!(
            (u - 370.0).abs() < 1e-9 && (v - 240.0).abs() < 1e-9,
            "{u} {v}"
        );
    }
}
