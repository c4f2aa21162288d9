#!/usr/bin/env python3
"""One client of bench/overload.sh: posts random soft or hard requests between the office
floor's rooms to a `baton serve` back to back, each with an Idempotency-Key (retried with the
same key when the server does not answer), and writes one JSON line per answer.

    overload_client.py DATA_DIR PORT OUT.jsonl TAG
"""
import json
import random
import sys
import time
import urllib.error
import urllib.request

ROOMS = ["mailroom", "reception", "R101", "R102", "R103", "R104", "R201", "R202", "R203",
         "R204", "kitchen", "printer", "lab", "meeting"]


def main():
    data, port, out, tag = sys.argv[1:5]
    url = f"http://127.0.0.1:{port}/api/v1/requests"
    token = open(f"{data}/operator-token").read().strip()
    rng = random.Random(tag)
    i = 0
    with open(out, "a") as f:
        while True:
            pickup, dropoff = rng.sample(ROOMS, 2)
            body = {"pickup": pickup, "dropoff": dropoff, "window": rng.choice(["soft", "hard"])}
            key = f"{tag}-{i}"
            req = urllib.request.Request(url, method="POST", data=json.dumps(body).encode(), headers={
                "Authorization": f"Bearer {token}", "Idempotency-Key": key,
                "content-type": "application/json"})
            try:
                with urllib.request.urlopen(req, timeout=10) as r:
                    status, text = r.status, r.read().decode()
            except urllib.error.HTTPError as e:
                status, text = e.code, e.read().decode()
            except Exception as e:  # no answer: the same key again
                status, text = -1, str(e)
            f.write(json.dumps({"key": key, "status": status, "resp": text}) + "\n")
            f.flush()
            if status == -1:
                time.sleep(0.2)
                continue
            i += 1


if __name__ == "__main__":
    main()
