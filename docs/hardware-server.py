#!/usr/bin/env python3
"""Sketch of a robot-side server for imagine-tamp's robot protocol (docs/protocol.md).

Not run in CI. Replace the `Robot` methods with calls into your stack (for ROS 2: a
FollowJointTrajectory action client, a gripper action, the camera and perception topics).
Only the standard library is needed.

    python3 docs/hardware-server.py --listen 127.0.0.1:7878
    imagine-tamp solve problems/object-search/shelf.toml --connect 127.0.0.1:7878
"""

import argparse
import base64
import json
import socket
import struct

PROTOCOL, VERSION = "imagine-tamp-robot", 1
MAX_FRAME = 16 * 1024 * 1024
JOINTS = [f"panda_joint{i}" for i in range(1, 8)] + ["panda_finger_joint1"]


def read_frame(sock):
    header = recv_exact(sock, 4)
    if header is None:
        return None  # clean close
    (length,) = struct.unpack(">I", header)
    if not 0 < length <= MAX_FRAME:  # check before allocating
        raise ValueError(f"frame of {length} bytes")
    payload = recv_exact(sock, length)
    if payload is None:
        raise ConnectionError("connection ended inside a frame")
    return json.loads(payload)


def recv_exact(sock, n):
    chunks, got = [], 0
    while got < n:
        chunk = sock.recv(min(n - got, 1 << 16))
        if not chunk:
            return None if got == 0 else b""
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def send(sock, request_id, body):
    payload = json.dumps({"id": request_id, "body": body}).encode()
    sock.sendall(struct.pack(">I", len(payload)) + payload)


def pose(position, quaternion_xyzw):
    return {"position": list(position), "orientation": list(quaternion_xyzw)}


class Refused(Exception):
    """The command was checked and not started: nothing moved."""


class Robot:
    """Your robot. Every method blocks until done."""

    def state(self):
        joints = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.04]  # read the controller
        return {"joints": joints, "gripper_opening": 0.08, "holding": None,
                "base": pose([0, 0, 0], [0, 0, 0, 1]), "tcp": pose([0.3, 0, 0.5], [1, 0, 0, 0])}

    def follow(self, waypoints, times, allowed_contacts):
        # e.g. control_msgs/FollowJointTrajectory with time_from_start = times[k]; raise
        # Refused if your own checks (limits, collision monitor) reject it before moving.
        return {"waypoints": len(waypoints), "duration": times[-1], "final_state": self.state()}

    def observe(self):
        w = h = 64  # resample to square pixels, principal point at the centre
        rgb = bytes(3 * w * h)
        depth = struct.pack(f"<{w * h}f", *([float("inf")] * (w * h)))
        labels = ["chips_can"]  # instance segmentation, names as in the world file
        mask = struct.pack(f"<{w * h}I", *([0xFFFFFFFF] * (w * h)))
        return {
            "camera": {"pose": pose([0.3, 0, 0.6], [1, 0, 0, 0]), "width": w, "height": h,
                       "vertical_fov_deg": 60.0, "near": 0.01, "far": 5.0},
            "rgb": base64.b64encode(rgb).decode(),
            "depth": base64.b64encode(depth).decode(),
            "segmentation": {"labels": labels, "mask": base64.b64encode(mask).decode()},
            "objects": [],      # [{"label": name, "pose": pose(...)}] from pose estimation
            "detected": None,   # the target's pose once the detector sees it
            "sequence": 0,
        }

    def grasp(self, name):
        return {"object": name, "object_in_tcp": pose([0, 0, 0], [0, 0, 0, 1]), "opening": 0.06}

    def release(self):
        return {"object": "chips_can", "released_pose": pose([0.5, 0, 0.3], [0, 0, 0, 1]),
                "opening": 0.08}

    def stop(self):
        pass


def serve(conn, robot, token):
    greeted = False
    while True:
        try:
            frame = read_frame(conn)
        except (ValueError, json.JSONDecodeError) as e:
            send(conn, 0, {"type": "error", "code": "bad_request", "message": str(e)})
            return
        if frame is None:
            return
        rid, body = frame["id"], frame["body"]
        kind = body.get("type")
        if not greeted:
            if kind != "hello" or body.get("protocol") != PROTOCOL or body.get("version") != VERSION:
                send(conn, rid, {"type": "error", "code": "version_mismatch",
                                 "message": f"this server speaks {PROTOCOL} version {VERSION}"})
                return
            if token is not None and body.get("token") != token:
                send(conn, rid, {"type": "error", "code": "unauthorized", "message": "bad token"})
                return
            greeted = True
            send(conn, rid, {"type": "hello", "protocol": PROTOCOL, "version": VERSION,
                             "server": "sketch", "joint_names": JOINTS})
            continue
        try:
            if kind == "robot_state":
                reply = {"type": "robot_state", **robot.state()}
            elif kind == "observe":
                reply = {"type": "observation", **robot.observe()}
            elif kind == "execute_trajectory":
                reply = {"type": "motion_done", **robot.follow(
                    body["waypoints"], body["times"], body.get("allowed_contacts", []))}
            elif kind == "grasp":
                reply = {"type": "grasped", **robot.grasp(body["object"])}
            elif kind == "release":
                reply = {"type": "released", **robot.release()}
            elif kind == "stop":
                robot.stop()
                reply = {"type": "stopped"}
            else:
                reply = {"type": "error", "code": "unsupported", "message": kind}
        except Refused as e:
            reply = {"type": "error", "code": "refused", "message": str(e)}
        except Exception as e:  # the robot may have moved: the planner stops the run
            robot.stop()
            reply = {"type": "error", "code": "aborted", "message": str(e)}
        send(conn, rid, reply)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--listen", default="127.0.0.1:7878")
    parser.add_argument("--token")
    args = parser.parse_args()
    host, port = args.listen.rsplit(":", 1)
    with socket.create_server((host, int(port))) as server:
        print("listening on", server.getsockname(), flush=True)
        while True:
            conn, _ = server.accept()
            with conn:
                serve(conn, Robot(), args.token)


if __name__ == "__main__":
    main()
