//! The UV measurement: how blue a UV-lit frame is.

use hal::{Frame, Level, LevelThresholds, PixelEncoding};
use serde::{Deserialize, Serialize};

use crate::config::check_thresholds;
use crate::error::PerceptionError;
use crate::raster::check_colour_frame;

/// A UV reading of one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UvReading {
    /// Sum of the blue channel over sum of the red channel: UV-reflective powder glows blue,
    /// so the ratio grows with the powder in view.
    pub blue_to_red: f64,
    /// The ratio discretised: the network's observation `U`.
    pub level: Level,
}

/// The blue-to-red ratio of a UV-lit colour frame and its level.
pub fn uv_level(frame: &Frame, thresholds: &LevelThresholds) -> Result<UvReading, PerceptionError> {
    check_colour_frame(frame, "UV frame")?;
    if frame.encoding.channels() != 3 {
        // The level is a ratio of blue to red: a grey frame cannot tell it.
        return Err(PerceptionError::WrongChannels {
            what: "UV frame".to_string(),
            found: frame.encoding.channels(),
            expected: "3 (a colour frame, rgb8 or bgr8: the UV level is blue over red)".to_string(),
        });
    }
    check_thresholds(thresholds, "uv_thresholds")?;
    let (ri, bi) = match frame.encoding {
        PixelEncoding::Bgr8 => (2, 0),
        _ => (0, 2),
    };
    let (mut red, mut blue) = (0u64, 0u64);
    for px in frame.data.chunks_exact(3) {
        red += u64::from(px[ri]);
        blue += u64::from(px[bi]);
    }
    if red == 0 {
        return Err(PerceptionError::InvalidFrame {
            detail: "the UV frame has no red light at all: the blue-to-red ratio is undefined \
                     (is the camera covered?)"
                .to_string(),
        });
    }
    let blue_to_red = blue as f64 / red as f64;
    Ok(UvReading {
        blue_to_red,
        level: thresholds.level(blue_to_red),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ratio_is_exact_and_channel_order_is_respected() {
        // Two pixels: (R, G, B) = (100, 0, 50) and (100, 0, 250): ratio 300 / 200 = 1.5.
        let rgb = Frame::new(
            0.0,
            2,
            1,
            PixelEncoding::Rgb8,
            vec![100, 0, 50, 100, 0, 250],
        )
        .unwrap();
        let t = LevelThresholds::new(1.0, 1.5);
        let r = uv_level(&rgb, &t).unwrap();
        assert!((r.blue_to_red - 1.5).abs() < 1e-12);
        assert_eq!(r.level, Level::High);
        let bgr = Frame::new(
            0.0,
            2,
            1,
            PixelEncoding::Bgr8,
            vec![50, 0, 100, 250, 0, 100],
        )
        .unwrap();
        assert!((uv_level(&bgr, &t).unwrap().blue_to_red - 1.5).abs() < 1e-12);
        let mono = Frame::new(0.0, 2, 1, PixelEncoding::Mono8, vec![1, 2]).unwrap();
        assert!(matches!(
            uv_level(&mono, &t),
            Err(PerceptionError::WrongChannels { found: 1, .. })
        ));
        let black = Frame::new(0.0, 1, 1, PixelEncoding::Rgb8, vec![0, 0, 0]).unwrap();
        assert!(uv_level(&black, &t).is_err());
    }
}
