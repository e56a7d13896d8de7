"""A hostile publisher for the tests: floods /effort_controller/commands with rejected
(wrong-length) commands as fast as it can for `seconds` s, then prints how many it sent.

    python flood.py SECONDS
"""

import sys
import time

import rclpy
from std_msgs.msg import Float64MultiArray


def main() -> int:
    seconds = float(sys.argv[1])
    rclpy.init()
    node = rclpy.create_node("flood", start_parameter_services=False)
    publisher = node.create_publisher(Float64MultiArray, "/effort_controller/commands", 10)
    message = Float64MultiArray(data=[1.0, 2.0])  # wrong length: always rejected
    print("flooding", flush=True)
    sent = 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:  # bounded: ends by itself
        for _ in range(100):
            publisher.publish(message)
        sent += 100
    print(f"sent {sent}", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
