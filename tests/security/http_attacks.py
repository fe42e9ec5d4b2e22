#!/usr/bin/env python3
"""Hostile HTTP against gaitpredictd on loopback, small and bounded (issue 14).

  http_attacks.py framing PORT
      Smuggling-prone requests (two Content-Length, Content-Length with
      Transfer-Encoding: chunked, Transfer-Encoding: gzip, %00 in a query
      value, /v1%2Fhealth, a Content-Length not in digits): each must get
      400 within 3 s. (A raw NUL inside a header value is not refused:
      libmicrohttpd 0.9.75 cuts the value at it and keeps no length.)
  http_attacks.py many-params PORT N
      GET /v1/predictions with N query parameters: must be answered (4xx)
      within 3 s, and a normal request afterwards 200.
  http_attacks.py slowloris PORT N HEAD_TIMEOUT_S
      N connections trickle a request head one byte every 0.5 s (run the
      daemon with --max-connections N, so they hold every slot); each must
      be closed by the server within HEAD_TIMEOUT_S + 2 s, and then 4
      normal requests must get 200 within 3 s each.
  http_attacks.py slow-uploads PORT N UPLOAD_BYTES RECORDS_TOKEN GRACE_S TOTAL_S
      N connections send POST /v1/comparisons headers declaring
      Content-Length UPLOAD_BYTES, then one byte every 0.5 s; meanwhile
      POST /v1/predictions, /v1/records and /v1/jobs must not get 503, an
      upload from another address (127.0.0.2) must not get 503, the
      trickling uploads must be closed within GRACE_S + 2.5 s, and an upload
      sent at 400 bytes/s (above the minimum rate) within TOTAL_S + 2 s but
      not before TOTAL_S - 0.5 s.

Each mode prints one line per case and exits 0 only if all hold. Every
socket has a timeout; nothing runs longer than ~30 s.
"""
import select
import socket
import sys
import time

HOST = "127.0.0.1"
PRED_Q = "leg_length_cm=89&body_mass_kg=70&cadence_steps_per_min=110&samples=11"
failures = []


def connect(port, source=None, timeout=3.0):
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.settimeout(timeout)
    if source:
        s.bind((source, 0))
    s.connect((HOST, port))
    return s


def read_status(s, limit_s):
    """Status code of the response on s, or None if none within limit_s."""
    end = time.monotonic() + limit_s
    buf = b""
    while b"\r\n" not in buf:
        left = end - time.monotonic()
        if left <= 0:
            return None
        s.settimeout(left)
        try:
            d = s.recv(4096)
        except OSError:
            return None
        if not d:
            break
        buf += d
    try:
        return int(buf.split(b" ", 2)[1])
    except (IndexError, ValueError):
        return None


def exchange(port, raw, limit_s=3.0, source=None):
    """Send raw bytes, return (status or None, seconds)."""
    t0 = time.monotonic()
    try:
        s = connect(port, source)
        s.sendall(raw)
        st = read_status(s, limit_s)
        s.close()
    except OSError:
        st = None
    return st, time.monotonic() - t0


def expect(name, ok, detail):
    print("%-34s %s %s" % (name, "ok  " if ok else "FAIL", detail))
    if not ok:
        failures.append(name)


def json_post(path, body, extra=""):
    b = body.encode()
    return ("POST %s HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n%s"
            "Content-Length: %d\r\nConnection: close\r\n\r\n" % (path, extra, len(b))).encode() + b


def framing(port):
    pred = b'{"leg_length_cm":89,"body_mass_kg":70,"cadence_steps_per_min":110}'
    cases = [
        ("control_health_200", 200,
         b"GET /v1/health HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"),
        ("two_content_lengths", 400,
         b"POST /v1/predictions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
         b"Content-Length: %d\r\nContent-Length: 2\r\nConnection: close\r\n\r\n" % len(pred)
         + pred),
        ("content_length_and_chunked", 400,
         b"POST /v1/predictions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
         b"Content-Length: 4\r\nTransfer-Encoding: chunked\r\nConnection: close\r\n\r\n"
         + b"%x\r\n" % len(pred) + pred + b"\r\n0\r\n\r\n"),
        ("transfer_encoding_gzip", 400,
         b"POST /v1/predictions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
         b"Transfer-Encoding: gzip\r\nConnection: close\r\n\r\n" + pred),
        ("nul_in_query_value", 400,
         b"GET /v1/predictions?leg_length_cm=89%00abc&body_mass_kg=70"
         b"&cadence_steps_per_min=110 HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"),
        ("encoded_slash_in_path", 400,
         b"GET /v1%2Fhealth HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"),
        ("content_length_not_digits", 400,
         b"POST /v1/predictions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
         b"Content-Length: +66\r\nConnection: close\r\n\r\n" + pred),
    ]
    for name, want, raw in cases:
        st, secs = exchange(port, raw)
        expect(name, st == want and secs < 3.0,
               "status=%s want=%d seconds=%.3f" % (st, want, secs))


def many_params(port, n):
    q = "&".join("p%d=1" % i for i in range(n)) + "&" + PRED_Q
    raw = ("GET /v1/predictions?%s HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
           % q).encode()
    st, secs = exchange(port, raw)
    expect("params_%d_answered" % n, st is not None and 400 <= st < 500 and secs < 3.0,
           "status=%s seconds=%.3f uri_bytes=%d" % (st, secs, len(q)))
    st, secs = exchange(port, ("GET /v1/predictions?%s HTTP/1.1\r\nHost: x\r\n"
                               "Connection: close\r\n\r\n" % PRED_Q).encode())
    expect("normal_request_after", st == 200, "status=%s seconds=%.3f" % (st, secs))


def closed_by_server(s):
    """True if the server closed s (EOF, reset or an answer then EOF)."""
    s.setblocking(False)
    try:
        while True:
            d = s.recv(4096)
            if not d:
                return True
    except BlockingIOError:
        return False
    except OSError:
        return True


def trickle(socks, closed_at, t0):
    for i, s in enumerate(socks):
        if i in closed_at:
            continue
        try:
            s.sendall(b"a")
        except OSError:
            closed_at[i] = time.monotonic() - t0
            continue
        if closed_by_server(s):
            closed_at[i] = time.monotonic() - t0
        s.setblocking(True)
        s.settimeout(3.0)


def slowloris(port, n, head_s):
    socks = []
    for _ in range(n):
        s = connect(port)
        s.sendall(b"GET /v1/health HTTP/1.1\r\nHost: x\r\nX-Slow: ")
        socks.append(s)
    t0 = time.monotonic()
    closed_at = {}
    while time.monotonic() - t0 < head_s + 2.0 and len(closed_at) < n:
        trickle(socks, closed_at, t0)
        time.sleep(0.5)
    worst = max(closed_at.values()) if closed_at else float("nan")
    expect("slow_heads_closed", len(closed_at) == n,
           "closed=%d of %d worst_s=%.2f limit_s=%.1f" % (len(closed_at), n, worst, head_s + 2))
    good, lat = 0, []
    for _ in range(4):
        st, secs = exchange(port, ("GET /v1/predictions?%s HTTP/1.1\r\nHost: x\r\n"
                                   "Connection: close\r\n\r\n" % PRED_Q).encode())
        lat.append(secs)
        good += st == 200
    expect("normal_requests_answered", good == 4,
           "200=%d of 4 worst_s=%.3f" % (good, max(lat)))
    for s in socks:
        s.close()


def slow_uploads(port, n, upload_bytes, token, grace_s, total_s):
    head = ("POST /v1/comparisons HTTP/1.1\r\nHost: x\r\nContent-Type: text/csv\r\n"
            "Content-Length: %d\r\n\r\n" % upload_bytes).encode()
    socks = []
    for _ in range(n):
        s = connect(port)
        s.sendall(head + b"a")
        socks.append(s)
    t0 = time.monotonic()
    # The uploads over this client's share are answered 503 at once, the
    # others are held (no answer until the rate deadline closes them, with
    # no 503). Wait for the answers, not a fixed 0.3 s: a loaded machine
    # can take longer to answer all of them. Done as soon as all but the 2
    # a client may hold are answered, else at GRACE_S (the held ones are
    # closed then, and a held upload is never answered 503, so the wait
    # cannot turn one into a refusal); the counts below still fail if the
    # daemon holds more or fewer.
    answered = {}
    while len(answered) < n - 2 and time.monotonic() < t0 + grace_s:
        ready, _, _ = select.select([s for s in socks if s not in answered], [], [], 0.05)
        for s in ready:
            try:
                answered[s] = s.recv(4096)
            except OSError:
                answered[s] = b""
    held = [s for s in socks if s not in answered]
    for s in held:
        s.settimeout(3.0)
    refused = sum(d.startswith(b"HTTP/1.1 503") for d in answered.values())
    body = '{"leg_length_cm":89,"body_mass_kg":70,"cadence_steps_per_min":110,"samples":11}'
    rec = ('{"patient_id":"p-slow","clinician_id":"c-slow","leg_length_cm":89,'
           '"body_mass_kg":70,"cadence_steps_per_min":110,"samples":5}')
    auth = "Authorization: Bearer %s\r\n" % token
    for name, raw in [("predictions_post", json_post("/v1/predictions", body)),
                      ("records_post", json_post("/v1/records", rec, auth)),
                      ("jobs_post", json_post("/v1/jobs", "{}"))]:
        st, secs = exchange(port, raw)
        expect(name + "_not_503", st is not None and st != 503,
               "status=%s seconds=%.3f (%d uploads held, %d refused 503)"
               % (st, secs, len(held), refused))
    other = ("POST /v1/comparisons HTTP/1.1\r\nHost: x\r\nContent-Type: text/csv\r\n"
             "Content-Length: 3\r\nConnection: close\r\n\r\nabc").encode()
    st, secs = exchange(port, other, source="127.0.0.2")
    expect("upload_from_other_address_not_503", st is not None and st != 503,
           "status=%s seconds=%.3f" % (st, secs))
    # --max-uploads-per-client 2 (the default): two held, the rest 503 at once
    expect("uploads_per_client_capped", len(held) == 2 and refused == n - 2,
           "held=%d refused_503=%d of %d" % (len(held), refused, n))
    # a steady upload above the minimum rate: only the total deadline ends it
    steady = connect(port, "127.0.0.3")
    steady.sendall(head)
    t1 = time.monotonic()
    steady_closed = None
    closed_at = {}
    while time.monotonic() - t1 < total_s + 2.0 and steady_closed is None:
        trickle(held, closed_at, t0)
        for _ in range(5):  # 5 x 40 bytes every 0.5 s: 400 bytes/s
            try:
                steady.sendall(b"x" * 40)
            except OSError:
                steady_closed = time.monotonic() - t1
                break
            time.sleep(0.1)
        if steady_closed is None and closed_by_server(steady):
            steady_closed = time.monotonic() - t1
        steady.setblocking(True)
        steady.settimeout(3.0)
    trickle(held, closed_at, t0)
    worst = max(closed_at.values()) if closed_at else float("nan")
    expect("trickling_uploads_closed", len(closed_at) == len(held) and worst <= grace_s + 2.5,
           "closed=%d of %d worst_s=%.2f limit_s=%.1f"
           % (len(closed_at), len(held), worst, grace_s + 2.5))
    expect("steady_upload_closed_at_total_deadline",
           steady_closed is not None and total_s - 0.5 <= steady_closed <= total_s + 2.0,
           "closed_after_s=%s total_s=%.1f" % (
               "%.2f" % steady_closed if steady_closed is not None else "never", total_s))
    # every reservation released: an upload from the first address is read again
    st, secs = exchange(port, other)
    expect("upload_after_release_not_503", st is not None and st != 503,
           "status=%s seconds=%.3f" % (st, secs))
    for s in socks + [steady]:
        s.close()


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    mode, port = sys.argv[1], int(sys.argv[2])
    a = sys.argv[3:]
    if mode == "framing":
        framing(port)
    elif mode == "many-params":
        many_params(port, int(a[0]))
    elif mode == "slowloris":
        slowloris(port, int(a[0]), float(a[1]))
    elif mode == "slow-uploads":
        slow_uploads(port, int(a[0]), int(a[1]), a[2], float(a[3]), float(a[4]))
    else:
        sys.exit(__doc__)
    print("http_attacks %s: %d failure(s)" % (mode, len(failures)))
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
