#!/usr/bin/python3
"""A live-loop client of mss: drives a tool's centre along a horizontal circle while pressing it
down, and records the force the tissue exerts on the tool at every sample.

mss side (scene options): tools probe, tool_probe_input SOCKET, tool_probe_input_rate RATE.
Protocol (one ASCII line per Unix datagram): the client sends "n x y z" targets (n: the states
received so far), mss answers each
sample with "t fx fy fz cx cy cz contacts" and ends with "end" (src/contact/live_input.hpp).

  runs/tools/tool_client.py --socket /tmp/mss-probe.sock --start 0.05,0.05,0.1201 \
      --radius 0.01 --depth 0.01 --period 0.5 --rate 1000 --output forces.csv
"""
import argparse
import math
import os
import socket
import sys
import time


def parse_vector(text):
    values = [float(v) for v in text.split(",")]
    if len(values) != 3:
        raise argparse.ArgumentTypeError("needs x,y,z")
    return values


def target(args, t):
    """The circle of radius `radius` around the start, reached after one period of descent."""
    press = min(1.0, t / args.descent) if args.descent > 0 else 1.0
    angle = 2 * math.pi * t / args.period
    x0, y0, z0 = args.start
    return (x0 + press * args.radius * (math.cos(angle) - 1), y0 + press * args.radius * math.sin(angle),
            z0 - press * args.depth)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--socket", required=True, help="mss's socket (tool_NAME_input)")
    parser.add_argument("--start", type=parse_vector, required=True, help="the tool's starting centre x,y,z")
    parser.add_argument("--radius", type=float, default=0.01, help="circle radius (m)")
    parser.add_argument("--depth", type=float, default=0.01, help="how far the tool is pressed down (m)")
    parser.add_argument("--descent", type=float, default=0.1, help="time to press down (s)")
    parser.add_argument("--period", type=float, default=0.5, help="time of one circle (s)")
    parser.add_argument("--rate", type=float, default=1000, help="mss's tool_NAME_input_rate (1/s)")
    parser.add_argument("--timeout", type=float, default=60, help="seconds to wait for mss")
    parser.add_argument("--output", required=True, help="CSV of the samples")
    args = parser.parse_args()

    own = args.socket + ".client"
    if os.path.exists(own):
        os.unlink(own)
    link = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    link.bind(own)
    link.settimeout(args.timeout)
    deadline = time.monotonic() + args.timeout
    first = "0 %.17g %.17g %.17g" % target(args, 1.0 / args.rate)
    while True:  # mss binds its socket after its set-up
        try:
            link.sendto(first.encode(), args.socket)
            break
        except (FileNotFoundError, ConnectionRefusedError):
            if time.monotonic() > deadline:
                sys.exit("tool_client.py: no mss socket at %s after %g s" % (args.socket, args.timeout))
            time.sleep(0.01)
    rows = []
    try:
        while True:
            message = link.recv(512).decode().strip()
            if message == "end":
                break
            values = message.split()
            t = float(values[0])
            rows.append(values)
            answer = "%d %.17g %.17g %.17g" % ((len(rows),) + target(args, t + 1.0 / args.rate))
            link.sendto(answer.encode(), args.socket)
    except socket.timeout:
        sys.exit("tool_client.py: mss sent nothing for %g s" % args.timeout)
    finally:
        link.close()
        os.unlink(own)
    with open(args.output, "w") as out:
        out.write("time,force_x,force_y,force_z,x,y,z,contacts\n")
        for values in rows:
            out.write(",".join(values) + "\n")
    print("tool_client.py: %d samples, last force %s N" % (len(rows), ", ".join(rows[-1][1:4]) if rows else "-"))


if __name__ == "__main__":
    main()
