#!/usr/bin/env python3
"""Slow clients against gaitpredictd on loopback, bounded in count and time.

  slow_clients.py PORT --idle N --trickle M [--source 127.0.0.2] [--seconds S]
                  [--normal K] [--max-latency 1.0] [--expect-timeout T]

Opens N idle connections and M connections that trickle a request's
headers one byte every 0.5 s, all from --source (another loopback
address, so a per-address limit applies to them and not to the normal
client), then makes K normal requests from 127.0.0.1 while they hold on.
Exits 0 when every normal request got 200 within --max-latency seconds.
With --expect-timeout T it also requires that the server closed the idle
connections within T seconds. Prints one summary line.
"""
import argparse
import http.client
import socket
import sys
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("port", type=int)
    ap.add_argument("--idle", type=int, default=100)
    ap.add_argument("--trickle", type=int, default=20)
    ap.add_argument("--source", default="127.0.0.2")
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--normal", type=int, default=20)
    ap.add_argument("--max-latency", type=float, default=1.0)
    ap.add_argument("--expect-timeout", type=float, default=0.0)
    a = ap.parse_args()
    if not a.source.startswith("127."):
        sys.exit("slow_clients: loopback sources only")

    def connect():
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.settimeout(2.0)
        s.bind((a.source, 0))
        s.connect(("127.0.0.1", a.port))
        return s

    idle, trickle, refused = [], [], 0
    for i in range(a.idle + a.trickle):
        try:
            s = connect()
        except OSError:
            refused += 1
            continue
        (idle if i < a.idle else trickle).append(s)
    start = time.monotonic()
    for s in trickle:
        try:
            s.sendall(b"GET /v1/health HTTP/1.1\r\nHost: x\r\nX-Slow: ")
        except OSError:
            pass

    lat, bad = [], 0
    deadline = start + a.seconds
    n = 0
    next_trickle = time.monotonic()
    while n < a.normal and time.monotonic() < deadline + 10:
        now = time.monotonic()
        if now >= next_trickle:
            for s in trickle:
                try:
                    s.sendall(b"a")
                except OSError:
                    pass
            next_trickle = now + 0.5
        t0 = time.monotonic()
        try:
            c = http.client.HTTPConnection("127.0.0.1", a.port, timeout=5)
            c.request("GET", "/v1/predictions?leg_length_cm=90&body_mass_kg=70"
                             "&cadence_steps_per_min=%d&samples=11" % (100 + n % 40))
            r = c.getresponse()
            r.read()
            c.close()
            if r.status != 200:
                bad += 1
        except OSError:
            bad += 1
        lat.append(time.monotonic() - t0)
        n += 1
        time.sleep(max(0.0, min(a.seconds / max(a.normal, 1), deadline - time.monotonic())))

    # Which attacker connections did the server close (refused over the
    # per-address limit, or timed out)?
    closed = 0
    if a.expect_timeout > 0:
        end = start + a.expect_timeout
        while time.monotonic() < end:
            time.sleep(0.2)
    for s in idle:
        s.setblocking(False)
        try:
            d = s.recv(1)
            if d == b"":
                closed += 1
        except BlockingIOError:
            pass
        except OSError:
            closed += 1
    for s in idle + trickle:
        s.close()
    worst = max(lat) if lat else float("inf")
    print("slow_clients: idle=%d trickle=%d connect_refused=%d idle_closed_by_server=%d "
          "normal=%d failed=%d worst_latency_s=%.3f"
          % (len(idle), len(trickle), refused, closed, len(lat), bad, worst))
    ok = bad == 0 and len(lat) == a.normal and worst <= a.max_latency
    if a.expect_timeout > 0:
        ok = ok and closed == len(idle)
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
