//! Topic names of a log: ours by default, configurable for rosbag2 files recorded on the rover.

/// The topics a log's streams are on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topics {
    /// Arm camera frames (`sensor_msgs/msg/Image`).
    pub image: String,
    /// Localisation (`geometry_msgs/msg/PoseStamped`).
    pub pose: String,
    /// Drive commands (`geometry_msgs/msg/Twist`).
    pub cmd_vel: String,
    /// UV lamp state (`std_msgs/msg/Bool`).
    pub uv_lamp: String,
    /// Prefix of belief maps (`nav_msgs/msg/OccupancyGrid`), one per latent variable state.
    pub belief_prefix: String,
    /// Planner decisions (`std_msgs/msg/String`, JSON text).
    pub decision: String,
    /// Ground truth of simulated runs: the true location type of every map cell
    /// (`nav_msgs/msg/OccupancyGrid`, cell value = type index 0, 1, 2, or -1 where unknown).
    pub ground_truth: String,
}

impl Topics {
    /// The camera's intrinsics (`sensor_msgs/msg/CameraInfo`): `camera_info` beside the image
    /// topic, as ROS 2 camera drivers publish it (`/arm_camera/image_raw` gives
    /// `/arm_camera/camera_info`).
    pub fn camera_info(&self) -> String {
        match self.image.rsplit_once('/') {
            Some((namespace, _)) => format!("{namespace}/camera_info"),
            None => "camera_info".to_string(),
        }
    }
}

impl Default for Topics {
    fn default() -> Self {
        Self {
            image: "/arm_camera/image_raw".to_string(),
            pose: "/localization/pose".to_string(),
            cmd_vel: "/cmd_vel".to_string(),
            uv_lamp: "/uv_lamp".to_string(),
            belief_prefix: "/belief/".to_string(),
            decision: "/planner/decision".to_string(),
            ground_truth: "/ground_truth/location_type".to_string(),
        }
    }
}
