#!/usr/bin/env python3
"""One GenerateGrasps call against a running generator_node: the visible faces of a 6 x 4 x 10 cm
box standing on the table (the generator tests' object). Exits 0 when grasps come back.

    install_smoke_client.py [SERVICE]     # default /generator/generate_grasps
"""
import sys

import rospy
from sensor_msgs import point_cloud2
from std_msgs.msg import Header

from graspldm_ros.srv import GenerateGrasps, GenerateGraspsRequest


def box_surface(centre, half, spacing):
    """Surface points of an axis-aligned box without its bottom face (it rests on the table)."""
    points = []
    for axis in range(3):
        u, w = (axis + 1) % 3, (axis + 2) % 3
        nu = int(round(2 * half[u] / spacing))
        nw = int(round(2 * half[w] / spacing))
        for side in (-1, 1):
            if axis == 2 and side < 0:
                continue
            for i in range(nu + 1):
                for j in range(nw + 1):
                    p = [0.0, 0.0, 0.0]
                    p[axis] = side * half[axis]
                    p[u] = -half[u] + 2 * half[u] * i / nu
                    p[w] = -half[w] + 2 * half[w] * j / nw
                    points.append(tuple(c + q for c, q in zip(centre, p)))
    return points


def main():
    service = sys.argv[1] if len(sys.argv) > 1 else "/generator/generate_grasps"
    rospy.init_node("install_smoke_client", anonymous=True)
    rospy.wait_for_service(service, timeout=120.0)
    header = Header(frame_id="world", stamp=rospy.Time.now())
    cloud = point_cloud2.create_cloud_xyz32(
        header, box_surface((0.1, 0.05, 0.05), (0.03, 0.02, 0.05), 0.004))
    request = GenerateGraspsRequest(cloud=cloud, object_id=-1, num_grasps=10, seed=1)
    response = rospy.ServiceProxy(service, GenerateGrasps)(request)
    n = len(response.grasps.grasps)
    print(f"{service}: success={response.success} grasps={n} gripper={response.grasps.gripper} "
          f"({response.message})")
    return 0 if response.success and n > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
