#!/usr/bin/env python3
"""Opens a Continuum MCAP record with the official MCAP reader and its ROS 2 decoder and prints
what it decodes: a check, independent of this project's own reader, that Foxglove and rosbag2's
tools can read the file.

    pip install mcap mcap-ros2-support
    python3 scripts/check_mcap_official.py out/mission/mission.mcap
"""
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def main(path: str) -> int:
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        print(f"profile {header.profile!r}, library {header.library!r}")
        counts: dict[str, tuple[str, int]] = {}
        for schema, channel, _message, decoded in reader.iter_decoded_messages():
            name, n = counts.get(channel.topic, (schema.name, 0))
            counts[channel.topic] = (name, n + 1)
            if n == 0 and schema.name == "sensor_msgs/msg/Image":
                assert len(decoded.data) == decoded.step * decoded.height, "image size"
        for topic, (name, n) in sorted(counts.items()):
            print(f"{topic:36} {name:32} {n:6}")
    return 0 if counts else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
