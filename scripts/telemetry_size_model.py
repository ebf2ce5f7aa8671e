#!/usr/bin/env python3
"""scripts/telemetry_size_model.py — what a run's CSV rows would cost as run.mcap under other
encodings: a model of the writer (MCAP Message records in one-second chunks compressed by the
zstd command line, 16-byte message index entries), to weigh encodings before writing them.
docs/telemetry.md ("Size and cost") quotes its figures.

Usage: telemetry_size_model.py CSV_RUN_FOLDER [--doubles] [--interleave] [--sequence]
                               [--batch N] [--level L] [--dump RAW]
  default: fixed point (um, 1e-6, udeg, ns), records grouped by channel, sequence 0, one
  sample a message; --batch N: N samples a message as packed column deltas; --dump RAW: the
  uncompressed chunk records into RAW (for `zstd -b`)."""
import argparse
import csv
import math
import os
import struct
import subprocess

STREAMS = [("head_pose", "time_ns"), ("robot_target", "time_ns"), ("robot_state", "time_ns"),
           ("commands", "send_ns"), ("frames", "swap_ns"), ("capture", "capture_ns")]


def varint(n):
    out = bytearray()
    while True:
        b, n = n & 0x7F, n >> 7
        out.append(b | 0x80 if n else b)
        if not n:
            return bytes(out)


def zigzag(n):
    return n << 1 if n >= 0 else ((-n) << 1) - 1


def scale(column):
    if column.endswith("_mm"):
        return 1e3
    return 1e6  # quaternion parts, degrees as udeg, ms as ns


def fixed(column, value, log_time):
    if column.endswith("_ns"):
        return int(value) - log_time
    if column.endswith(("_index", "_flag", "_code", "_count")):
        return int(value)
    v = float(value)
    return None if math.isnan(v) else int(round(v * scale(column)))


def sample_body(hdr, row, tcol, args):
    t = int(row[hdr.index(tcol)])
    body = b""
    for i, (c, v) in enumerate(zip(hdr, row)):
        tag = i + 1
        if args.doubles and not c.endswith(("_ns", "_index", "_flag", "_code", "_count")):
            body += struct.pack("<Bd", (tag << 3) | 1, float(v))
            continue
        x = fixed(c, v, t)
        if x is None or (x == 0 and c.endswith(("_ns", "_index", "_flag", "_code", "_count"))):
            continue
        body += varint(tag << 3) + varint(zigzag(x))
    return body


def batch_body(hdr, rows, tcol):
    t0 = int(rows[0][hdr.index(tcol)])
    body = b""
    for i, c in enumerate(hdr):
        vals = [fixed(c, r[i], 0) or 0 for r in rows]
        deltas = [vals[0] - (t0 if c == tcol else 0)] + [b - a for a, b in zip(vals, vals[1:])]
        packed = b"".join(varint(zigzag(d)) for d in deltas)
        body += varint(((i + 1) << 3) | 2) + varint(len(packed)) + packed
    return body


def records(folder, args):
    out = []
    for channel, (name, tcol) in enumerate(STREAMS, start=1):
        path = os.path.join(folder, name + ".csv")
        if not os.path.exists(path):
            continue
        rows = list(csv.reader(open(path)))
        hdr, rows = rows[0], rows[1:]
        step = args.batch
        for seq, at in enumerate(range(0, len(rows), step)):
            group = rows[at:at + step]
            t = int(group[0][hdr.index(tcol)])
            body = batch_body(hdr, group, tcol) if step > 1 else sample_body(hdr, group[0], tcol, args)
            sequence = seq if args.sequence else 0
            rec = struct.pack("<BQHIQQ", 5, 22 + len(body), channel, sequence, t, t) + body
            out.append((t // 10**9, channel, t, rec))
    return out


def main():
    p = argparse.ArgumentParser()
    p.add_argument("folder")
    p.add_argument("--doubles", action="store_true")
    p.add_argument("--interleave", action="store_true")
    p.add_argument("--sequence", action="store_true")
    p.add_argument("--batch", type=int, default=1)
    p.add_argument("--level", default="6")
    p.add_argument("--dump")
    args = p.parse_args()
    recs = records(args.folder, args)
    chunks = {}
    for c, ch, t, r in recs:
        chunks.setdefault(c, []).append((ch, t, r))
    compressed = index = 0
    raw = open(args.dump, "wb") if args.dump else None
    for _, lst in sorted(chunks.items()):
        lst.sort(key=(lambda x: x[1]) if args.interleave else (lambda x: (x[0], x[1])))
        data = b"".join(r for _, _, r in lst)
        if raw:
            raw.write(data)
        z = subprocess.run(["zstd", "-q", "-c", "-" + args.level], input=data,
                           capture_output=True, check=True).stdout
        compressed += len(z) + 80  # the Chunk record's own fields
        index += 16 * len(lst) + 15 * len({ch for ch, _, _ in lst})
    csv_bytes = sum(os.path.getsize(os.path.join(args.folder, n + ".csv"))
                    for n, _ in STREAMS if os.path.exists(os.path.join(args.folder, n + ".csv")))
    total = compressed + index
    print(f"messages {len(recs)} chunks {compressed} message_indexes {index} total {total} "
          f"csv {csv_bytes} ({100.0 * total / csv_bytes:.0f} % of the CSV)")


if __name__ == "__main__":
    main()
