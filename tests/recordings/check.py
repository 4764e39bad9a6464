#!/usr/bin/env python3
"""Independent check of graspbench recordings (MCAP for Foxglove, Rerun .rrd).

It shares no code with the Rust writer: MCAP files are read with the official `mcap`
Python reader, Foxglove messages are validated against the official JSON schemas vendored
from npm `@foxglove/schemas` (tests/recordings/schemas/), and .rrd files are checked by the
Rerun CLI of the pinned `rerun-sdk`.

    check.py check DIR_OR_FILE...      # every .mcap and .rrd below each argument
    check.py compare RUN_A RUN_B       # two runs (dirs or files): identical MCAP payloads,
                                       # `rerun rrd compare` on the .rrd files
    check.py selftest FILE.mcap        # the checker must reject broken copies of a good file

For each .mcap: the summary is present; every message decodes as JSON; message counts per
channel agree three ways (messages read, summary statistics, and the `<name>.counts.json`
sidecar written by the recorder); every `foxglove.*` message validates against the vendored
official schema (and the schema in the file is that schema); every other JSON-schema channel
validates against the schema it declares. For each .rrd: `rerun rrd verify`.

Exits non-zero on any failure; the last line reads `N passed, N failed`.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

import jsonschema
from mcap.reader import make_reader

HERE = Path(__file__).resolve().parent
SCHEMA_DIR = HERE / "schemas"


class Report:
    def __init__(self) -> None:
        self.passed = 0
        self.failed = 0

    def ok(self, what: str) -> None:
        self.passed += 1
        print(f"ok    {what}")

    def fail(self, what: str, why: str) -> None:
        self.failed += 1
        print(f"FAIL  {what}: {why}")


def vendored_schemas() -> dict[str, dict]:
    out = {}
    for p in sorted(SCHEMA_DIR.glob("foxglove.*.json")):
        schema = json.loads(p.read_text())
        out[schema["title"]] = schema
    return out


def validator_for(schema: dict) -> jsonschema.protocols.Validator:
    cls = jsonschema.validators.validator_for(schema, default=jsonschema.Draft202012Validator)
    cls.check_schema(schema)
    return cls(schema)


def find(paths: list[Path], suffix: str) -> list[Path]:
    files: list[Path] = []
    for p in paths:
        if p.is_dir():
            files.extend(sorted(p.rglob(f"*{suffix}")))
        elif p.suffix == suffix:
            files.append(p)
    return files


def check_mcap(path: Path, official: dict[str, dict], rep: Report) -> None:
    what = str(path)
    try:
        with path.open("rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                rep.fail(what, "no summary section or statistics (file not finalized?)")
                return
            validators: dict[int, jsonschema.protocols.Validator] = {}
            for sid, schema in summary.schemas.items():
                if schema.encoding != "jsonschema":
                    rep.fail(what, f"schema {schema.name!r} has encoding {schema.encoding!r}")
                    continue
                embedded = json.loads(schema.data)
                if schema.name.startswith("foxglove."):
                    if schema.name not in official:
                        rep.fail(what, f"{schema.name} is not among the vendored schemas")
                        continue
                    if embedded != official[schema.name]:
                        rep.fail(what, f"embedded {schema.name} differs from the official schema")
                    validators[sid] = validator_for(official[schema.name])
                else:
                    validators[sid] = validator_for(embedded)
            counts: Counter[int] = Counter()
            bad = 0
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                counts[channel.id] += 1
                if channel.message_encoding != "json":
                    bad += 1
                    rep.fail(what, f"{channel.topic}: message encoding {channel.message_encoding!r}")
                    continue
                try:
                    doc = json.loads(message.data)
                except (UnicodeDecodeError, json.JSONDecodeError) as e:
                    bad += 1
                    rep.fail(what, f"{channel.topic} seq {message.sequence}: not JSON ({e})")
                    continue
                v = validators.get(channel.schema_id)
                if v is None:
                    bad += 1
                    rep.fail(what, f"{channel.topic}: no usable schema")
                    continue
                err = next(iter(v.iter_errors(doc)), None)
                if err is not None:
                    bad += 1
                    loc = "/".join(str(x) for x in err.absolute_path)
                    rep.fail(what, f"{channel.topic} seq {message.sequence}: {loc}: {err.message}")
                if bad > 20:
                    rep.fail(what, "too many errors, stopping")
                    return
    except Exception as e:  # noqa: BLE001 - any reader failure is a failed check
        rep.fail(what, f"cannot read: {type(e).__name__}: {e}")
        return
    if bad == 0:
        rep.ok(f"{what}: {sum(counts.values())} messages decode and validate")

    by_topic = {summary.channels[c].topic: n for c, n in counts.items()}
    stats = {summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()}
    # Channels without messages may be absent from the statistics.
    stats_nz = {t: n for t, n in stats.items() if n}
    if by_topic != stats_nz:
        rep.fail(what, f"messages read {by_topic} != summary statistics {stats_nz}")
    elif summary.statistics.message_count != sum(counts.values()):
        rep.fail(what, f"statistics.message_count {summary.statistics.message_count} != {sum(counts.values())} read")
    else:
        rep.ok(f"{what}: counts match the summary statistics ({len(by_topic)} channels)")

    sidecar = path.with_name(path.name[: -len(".mcap")] + ".counts.json")
    if not sidecar.exists():
        rep.fail(what, f"expected-counts sidecar {sidecar.name} missing")
        return
    expected = json.loads(sidecar.read_text())
    exp = {t: n for t, n in expected["channels"].items() if n}
    if exp != by_topic:
        diff = {t: (exp.get(t), by_topic.get(t)) for t in set(exp) | set(by_topic) if exp.get(t) != by_topic.get(t)}
        rep.fail(what, f"counts differ from {sidecar.name} (expected, read): {diff}")
    elif expected.get("message_count") != sum(counts.values()):
        rep.fail(what, f"{sidecar.name} message_count {expected.get('message_count')} != {sum(counts.values())}")
    else:
        rep.ok(f"{what}: counts match {sidecar.name}")


def rerun_cli() -> str | None:
    exe = Path(sys.executable).with_name("rerun")
    return str(exe) if exe.exists() else shutil.which("rerun")


def run_rerun(args: list[str]) -> subprocess.CompletedProcess:
    cli = rerun_cli()
    if cli is None:
        raise FileNotFoundError("the `rerun` CLI (pip install rerun-sdk==0.36.3) is not installed")
    return subprocess.run([cli, *args], capture_output=True, text=True, timeout=600)


def check_rrd(path: Path, rep: Report) -> None:
    try:
        r = run_rerun(["rrd", "verify", str(path)])
    except (OSError, subprocess.TimeoutExpired) as e:
        rep.fail(str(path), str(e))
        return
    if r.returncode != 0:
        tail = (r.stderr or r.stdout).strip().splitlines()[-5:]
        rep.fail(str(path), "rerun rrd verify: " + " | ".join(tail))
    else:
        rep.ok(f"{path}: rerun rrd verify")


def mcap_messages(path: Path) -> list[tuple[str, int, int, int, bytes]]:
    with path.open("rb") as f:
        return [
            (c.topic, m.sequence, m.log_time, m.publish_time, m.data)
            for _, c, m in make_reader(f).iter_messages(log_time_order=False)
        ]


def pairs(a: Path, b: Path, suffix: str) -> list[tuple[Path, Path]]:
    if a.is_file() or b.is_file():
        return [(a, b)] if a.suffix == suffix and b.suffix == suffix else []
    out = []
    for fa in find([a], suffix):
        fb = b / fa.relative_to(a)
        out.append((fa, fb))
    return out


def compare(a: Path, b: Path, rep: Report) -> None:
    found = False
    for fa, fb in pairs(a, b, ".mcap"):
        found = True
        what = f"{fa} vs {fb}"
        if not fb.exists():
            rep.fail(what, "missing in the second run")
            continue
        ma, mb = mcap_messages(fa), mcap_messages(fb)
        if ma == mb:
            rep.ok(f"{what}: {len(ma)} identical MCAP messages")
        else:
            first = next((i for i, (x, y) in enumerate(zip(ma, mb)) if x != y), min(len(ma), len(mb)))
            rep.fail(what, f"{len(ma)} vs {len(mb)} messages, first difference at #{first}")
    for fa, fb in pairs(a, b, ".rrd"):
        found = True
        what = f"{fa} vs {fb}"
        if not fb.exists():
            rep.fail(what, "missing in the second run")
            continue
        try:
            r = run_rerun(["rrd", "compare", "--unordered", str(fa), str(fb)])
        except (OSError, subprocess.TimeoutExpired) as e:
            rep.fail(what, str(e))
            continue
        if r.returncode == 0:
            rep.ok(f"{what}: rerun rrd compare finds no difference")
        else:
            tail = (r.stderr or r.stdout).strip().splitlines()[-5:]
            rep.fail(what, "rerun rrd compare: " + " | ".join(tail))
    if not found:
        rep.fail(f"{a} vs {b}", "no .mcap or .rrd files to compare")


def selftest(good: Path, rep: Report) -> None:
    """Breaks copies of a good recording four ways; each must be rejected."""
    import tempfile

    from mcap.writer import Writer

    official = vendored_schemas()
    sidecar = good.with_name(good.name[: -len(".mcap")] + ".counts.json")
    rrd = good.with_suffix(".rrd")
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp)

        def broken(name: str) -> Path:
            d = base / name
            d.mkdir()
            shutil.copy(sidecar, d / sidecar.name)
            return d / good.name

        def expect_failure(what: str, run) -> None:
            probe = Report()
            with contextlib.redirect_stdout(io.StringIO()):
                run(probe)
            if probe.failed:
                rep.ok(f"selftest: {what} is rejected")
            else:
                rep.fail("selftest", f"{what} was accepted")

        baseline = Report()
        with contextlib.redirect_stdout(io.StringIO()):
            check_mcap(good, official, baseline)
        if baseline.failed or not baseline.passed:
            rep.fail("selftest", f"{good} does not pass to begin with")
            return

        p = broken("truncated")
        p.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
        expect_failure("a truncated MCAP file", lambda r: check_mcap(p, official, r))

        p2 = broken("count")
        shutil.copy(good, p2)
        counts = json.loads(sidecar.read_text())
        topic = next(iter(counts["channels"]))
        counts["channels"][topic] += 1
        (p2.parent / sidecar.name).write_text(json.dumps(counts))
        expect_failure(f"a wrong expected count on {topic}", lambda r: check_mcap(p2, official, r))

        p3 = broken("schema")
        with good.open("rb") as f, p3.open("wb") as out:
            w = Writer(out)
            w.start()
            sids: dict[int, int] = {}
            cids: dict[int, int] = {}
            dropped = False
            for s, c, m in make_reader(f).iter_messages(log_time_order=False):
                if s.id not in sids:
                    sids[s.id] = w.register_schema(s.name, s.encoding, s.data)
                if c.id not in cids:
                    cids[c.id] = w.register_channel(c.topic, c.message_encoding, sids[s.id])
                data = m.data
                if s.name.startswith("foxglove.") and not dropped:
                    doc = json.loads(data)
                    if "timestamp" in doc:
                        del doc["timestamp"]
                        data = json.dumps(doc).encode()
                        dropped = True
                w.add_message(cids[c.id], m.log_time, data, m.publish_time, m.sequence)
            w.finish()
        expect_failure("a Foxglove message without its timestamp", lambda r: check_mcap(p3, official, r))

        if rrd.exists():
            p4 = base / "truncated.rrd"
            p4.write_bytes(rrd.read_bytes()[: rrd.stat().st_size // 2])
            expect_failure("a truncated .rrd file", lambda r: check_rrd(p4, r))


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("check", help="check every .mcap and .rrd under the given paths")
    c.add_argument("paths", nargs="+", type=Path)
    c.add_argument("--skip-rrd", action="store_true", help="do not run `rerun rrd verify`")
    k = sub.add_parser("compare", help="compare two runs (directories or files)")
    k.add_argument("a", type=Path)
    k.add_argument("b", type=Path)
    t = sub.add_parser("selftest", help="check that broken copies of a good recording are rejected")
    t.add_argument("good", type=Path)
    args = ap.parse_args(argv)

    rep = Report()
    if args.cmd == "check":
        official = vendored_schemas()
        mcaps, rrds = find(args.paths, ".mcap"), find(args.paths, ".rrd")
        if not mcaps and not rrds:
            rep.fail(" ".join(map(str, args.paths)), "no .mcap or .rrd files found")
        for p in mcaps:
            check_mcap(p, official, rep)
        if not args.skip_rrd:
            for p in rrds:
                check_rrd(p, rep)
    elif args.cmd == "compare":
        compare(args.a, args.b, rep)
    else:
        selftest(args.good, rep)
    print(f"recordings: {rep.passed} passed, {rep.failed} failed")
    return 1 if rep.failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
