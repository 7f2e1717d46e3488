//! What the ROS 2 backend is told: the domain, the node, topic names, QoS, timeouts, the camera.

use serde::{Deserialize, Serialize};

use crate::frame::CameraModel;

/// Which message carries the rover's pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseType {
    /// `geometry_msgs/msg/PoseStamped`.
    PoseStamped,
    /// `nav_msgs/msg/Odometry` (its pose part).
    Odometry,
}

/// Which time a pose's age is measured from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseStamp {
    /// When the message arrived (the host's clock): right for publishers whose stamps are not
    /// wall-clock time (the simulator served over ROS 2 stamps simulated seconds).
    Arrival,
    /// The message's `header.stamp`, taken as wall-clock (UNIX epoch) time and compared with
    /// the host's wall clock: the age includes the time the pose spent in the localiser and in
    /// transit. The two clocks must agree (NTP, chrony); a stamp more than
    /// `pose_stamp_tolerance_s` in the future, or a zero stamp, is not trusted: the arrival
    /// time is used instead, with a warning, and counted.
    Header,
}

/// How the UV lamp is switched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LampInterface {
    /// Publish `std_msgs/msg/Bool` on `topics.uv_lamp`: fire and forget (a lamp that fails to
    /// light shows only in the frames).
    Topic,
    /// Call the `std_srvs/srv/SetBool` service `topics.uv_lamp` and wait for its answer: a
    /// refusal (`success: false`) or no answer within `lamp_timeout_s` is an error the mission
    /// sees.
    Service,
}

/// How ROS 2 services map onto DDS topics; it must be the one the rover's RMW uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ServiceMapping {
    /// The DDS-RPC "enhanced" mapping: Fast DDS, the default RMW of Humble and Jazzy.
    Enhanced,
    /// The DDS-RPC "basic" mapping (RTI Connext with `RMW_CONNEXT_REQUEST_REPLY_MAPPING=basic`).
    Basic,
    /// The mapping of `rmw_cyclonedds_cpp`.
    Cyclone,
}

impl From<ServiceMapping> for ros2_client::ServiceMapping {
    fn from(m: ServiceMapping) -> Self {
        match m {
            ServiceMapping::Enhanced => Self::Enhanced,
            ServiceMapping::Basic => Self::Basic,
            ServiceMapping::Cyclone => Self::Cyclone,
        }
    }
}

/// Topic names (absolute or relative to the node's namespace).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ros2Topics {
    /// Arm camera frames (`sensor_msgs/msg/Image`).
    pub image: String,
    /// Localisation.
    pub pose: String,
    /// The pose topic's type.
    pub pose_type: PoseType,
    /// The frame the poses must be in (`header.frame_id`, e.g. `map`); empty: not checked.
    /// A pose in another frame is refused, logged and counted.
    pub pose_frame_id: String,
    /// Drive commands (`geometry_msgs/msg/Twist`, body frame).
    pub cmd_vel: String,
    /// The UV lamp: a `std_msgs/msg/Bool` topic, or a `std_srvs/srv/SetBool` service when
    /// `lamp = "service"`.
    pub uv_lamp: String,
    /// Prefix of the belief maps (`nav_msgs/msg/OccupancyGrid`, one per location type).
    pub belief_prefix: String,
}

impl Default for Ros2Topics {
    fn default() -> Self {
        Self {
            image: "/arm_camera/image_raw".to_string(),
            pose: "/localization/pose".to_string(),
            pose_type: PoseType::PoseStamped,
            pose_frame_id: String::new(),
            cmd_vel: "/cmd_vel".to_string(),
            uv_lamp: "/uv_lamp".to_string(),
            belief_prefix: "/belief/".to_string(),
        }
    }
}

/// The ROS 2 backend's configuration (`[ros2]` of a rover file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ros2Config {
    /// The DDS domain (`ROS_DOMAIN_ID`), 0 to 232.
    pub domain_id: u16,
    /// The node's namespace (starts with `/`).
    pub namespace: String,
    /// The node's name.
    pub node_name: String,
    /// Topic names.
    pub topics: Ros2Topics,
    /// Reliable delivery (else best effort) for commands and the lamp.
    pub reliable_commands: bool,
    /// Queue depth of every topic.
    pub history_depth: usize,
    /// A capture that sees no new frame within this is `HalError::Timeout`, seconds.
    pub image_timeout_s: f64,
    /// A pose older than this is lost localisation (`HalError::Timeout`), seconds.
    pub pose_timeout_s: f64,
    /// Which time a pose's age is measured from (the drive stops on a pose older than the
    /// mission's `drive.pose_max_age_s`).
    pub pose_stamp: PoseStamp,
    /// With `pose_stamp = "header"`, how far in the future a stamp may be (clock offset
    /// between rover and host) and still count (as age zero), seconds.
    pub pose_stamp_tolerance_s: f64,
    /// Images larger than this are refused, bytes.
    pub max_image_bytes: usize,
    /// With no drive command for this long while moving, the watchdog stops the drive, seconds.
    pub watchdog_s: f64,
    /// Frames arriving within this long after the UV lamp is switched are not captured (the
    /// lamp warms up, and a frame in flight was taken before the switch), seconds.
    pub lamp_settle_s: f64,
    /// How the UV lamp is switched.
    pub lamp: LampInterface,
    /// The service mapping of `lamp = "service"`.
    pub service_mapping: ServiceMapping,
    /// With `lamp = "service"`, a switch not answered within this is `HalError::Timeout`
    /// (the request is repeated meanwhile; switching is idempotent), seconds.
    pub lamp_timeout_s: f64,
    /// The arm camera's geometry (ROS 2 images do not carry it).
    pub camera: CameraModel,
}

impl Default for Ros2Config {
    fn default() -> Self {
        Self {
            domain_id: 0,
            namespace: "/".to_string(),
            node_name: "continuum".to_string(),
            topics: Ros2Topics::default(),
            reliable_commands: true,
            history_depth: 4,
            image_timeout_s: 3.0,
            pose_timeout_s: 1.0,
            pose_stamp: PoseStamp::Arrival,
            pose_stamp_tolerance_s: 0.5,
            max_image_bytes: 16 << 20,
            watchdog_s: 0.5,
            lamp_settle_s: 0.25,
            lamp: LampInterface::Topic,
            service_mapping: ServiceMapping::Enhanced,
            lamp_timeout_s: 2.0,
            camera: CameraModel::default(),
        }
    }
}

/// The longest timeout or period of the interface, seconds (a day): longer is a mistake, and a
/// waiting time must fit in the clock's arithmetic.
pub const MAX_WAIT_S: f64 = 86_400.0;

/// The deepest topic queue: deeper queues hold stale data, and each slot can hold a frame.
pub const MAX_HISTORY_DEPTH: usize = 1000;

/// Why `token` (one part of a name between slashes) is not a valid ROS 2 name token.
fn token_error(token: &str) -> Option<String> {
    let Some(first) = token.chars().next() else {
        return Some("it has an empty part (two slashes in a row, or a slash at the end)".into());
    };
    if let Some(bad) = token
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_'))
    {
        return Some(format!(
            "character '{}' is not allowed (letters, digits, `_` and `/` only)",
            bad.escape_debug()
        ));
    }
    if first.is_ascii_digit() {
        return Some(format!("part `{token}` starts with a digit"));
    }
    if token.contains("__") {
        return Some(format!("part `{token}` holds `__`"));
    }
    None
}

/// Why `name` is not a topic or service name ROS 2 accepts (absolute `/a/b` or relative
/// `a/b`).
fn name_error(name: &str) -> Option<String> {
    let body = name.strip_prefix('/').unwrap_or(name);
    if body.is_empty() {
        return Some("it is empty".into());
    }
    body.split('/').find_map(token_error)
}

fn check_topic(key: &str, name: &str) -> Result<(), String> {
    match name_error(name) {
        Some(why) => Err(format!("{key}: `{name}` is not a ROS 2 name: {why}")),
        None => Ok(()),
    }
}

impl Ros2Config {
    /// Checks the values; the error names the key.
    pub fn validate(&self) -> Result<(), String> {
        if self.domain_id > 232 {
            return Err(format!("ros2.domain_id: {} is above 232", self.domain_id));
        }
        if !self.namespace.starts_with('/') {
            return Err(format!(
                "ros2.namespace: `{}` must start with /",
                self.namespace
            ));
        }
        if self.namespace != "/" {
            check_topic("ros2.namespace", &self.namespace)?;
        }
        if let Some(why) = token_error(&self.node_name) {
            return Err(format!(
                "ros2.node_name: `{}` is not a ROS 2 node name: {why}",
                self.node_name
            ));
        }
        let t = &self.topics;
        for (key, name) in [
            ("ros2.topics.image", &t.image),
            ("ros2.topics.pose", &t.pose),
            ("ros2.topics.cmd_vel", &t.cmd_vel),
            ("ros2.topics.uv_lamp", &t.uv_lamp),
        ] {
            check_topic(key, name)?;
        }
        // The belief maps are `<belief_prefix><name>`: the prefix must make a name with one.
        if let Some(why) = name_error(&format!("{}location_type_0", t.belief_prefix)) {
            return Err(format!(
                "ros2.topics.belief_prefix: `{}` followed by a map name is not a ROS 2 name: {why}",
                t.belief_prefix
            ));
        }
        for (key, v) in [
            ("ros2.image_timeout_s", self.image_timeout_s),
            ("ros2.pose_timeout_s", self.pose_timeout_s),
            ("ros2.watchdog_s", self.watchdog_s),
            ("ros2.lamp_timeout_s", self.lamp_timeout_s),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= MAX_WAIT_S) {
                return Err(format!(
                    "{key}: {v} is not a positive number of seconds of at most {MAX_WAIT_S}"
                ));
            }
        }
        self.camera.validate("ros2.camera")?;
        for (key, v) in [
            ("ros2.lamp_settle_s", self.lamp_settle_s),
            ("ros2.pose_stamp_tolerance_s", self.pose_stamp_tolerance_s),
        ] {
            if !(v.is_finite() && (0.0..=MAX_WAIT_S).contains(&v)) {
                return Err(format!(
                    "{key}: {v} is not a non-negative number of seconds of at most {MAX_WAIT_S}"
                ));
            }
        }
        if self.history_depth == 0 || self.history_depth > MAX_HISTORY_DEPTH {
            return Err(format!(
                "ros2.history_depth: {} is not between 1 and {MAX_HISTORY_DEPTH}",
                self.history_depth
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_that_ros2_refuses_are_refused_in_a_sentence_naming_the_key() {
        let mut c = Ros2Config::default();
        c.topics.image = "/a b//c".into();
        let err = c.validate().unwrap_err();
        assert_eq!(
            err,
            "ros2.topics.image: `/a b//c` is not a ROS 2 name: character ' ' is not allowed \
             (letters, digits, `_` and `/` only)"
        );
        c.topics.image = "/arm//image".into();
        let err = c.validate().unwrap_err();
        assert!(err.contains("an empty part"), "{err}");
        c.topics.image = "/arm/2d".into();
        assert!(c.validate().unwrap_err().contains("starts with a digit"));
        c.topics.image = "camera/image_raw".into();
        assert_eq!(c.validate(), Ok(()));
        c.topics.belief_prefix = "/belief//".into();
        let err = c.validate().unwrap_err();
        assert!(
            err.starts_with("ros2.topics.belief_prefix: `/belief//`"),
            "{err}"
        );
        let c = Ros2Config {
            node_name: "rover-1".into(),
            ..Ros2Config::default()
        };
        assert!(c.validate().unwrap_err().starts_with("ros2.node_name"));
    }

    #[test]
    fn the_example_rover_files_camera_is_the_hal_camera_model_and_typos_are_refused() {
        let text = include_str!("../../../examples/rover.toml");
        let file: toml::Table = toml::from_str(text).unwrap();
        let ros2: Ros2Config = file["ros2"].clone().try_into().unwrap();
        assert_eq!(ros2.validate(), Ok(()));
        assert_eq!(
            ros2.camera,
            CameraModel {
                width: 800,
                height: 600,
                ground_sampling_m: 0.0005,
                centre_x_m: 0.5,
                centre_y_m: 0.0,
            }
        );
        let part: Ros2Config = toml::from_str("[camera]\ncentre_y_m = 0.05\n").unwrap();
        assert_eq!(part.camera.centre_y_m, 0.05);
        assert_eq!(part.camera.width, CameraModel::default().width);
        let err = toml::from_str::<Ros2Config>("[camera]\ncentre_y = 0.05\n").unwrap_err();
        assert!(
            err.to_string().contains("unknown field `centre_y`"),
            "{err}"
        );
    }

    #[test]
    fn waits_beyond_a_day_and_huge_queues_are_refused() {
        let c = Ros2Config {
            image_timeout_s: 1e300,
            ..Ros2Config::default()
        };
        assert!(c
            .validate()
            .unwrap_err()
            .starts_with("ros2.image_timeout_s"));
        let c = Ros2Config {
            pose_stamp_tolerance_s: f64::INFINITY,
            ..Ros2Config::default()
        };
        assert!(c
            .validate()
            .unwrap_err()
            .starts_with("ros2.pose_stamp_tolerance_s"));
        let c = Ros2Config {
            history_depth: 1 << 40,
            ..Ros2Config::default()
        };
        assert!(c.validate().unwrap_err().starts_with("ros2.history_depth"));
    }
}
