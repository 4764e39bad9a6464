"""The shipped Foxglove layout (docs/foxglove/graspbench_layout.json) resolves against real
recordings: every 3D panel follows a frame that /tf publishes and shows topics that exist as
foxglove.SceneUpdate; every Plot path resolves in every recording (its fields exist; a frictionless run's
friction use is null; a per-finger series of a finger that never touches, parked by a
two-finger grasp, is empty) and to numbers in at least one recording (topic names may be quoted,
`[:]` slices and `{field=="value"}` filters are supported, as in Foxglove's message paths); every Log panel renders a foxglove.Log topic; and every panel in the
configuration appears in the layout tree and vice versa.

Usage: check_foxglove_layout.py LAYOUT MCAP...
"""
import json
import re
import sys

from mcap.reader import make_reader


def leaves(node):
    if isinstance(node, str):
        return [node]
    return leaves(node["first"]) + leaves(node["second"])


def split_topic(path, topics):
    if path.startswith('"'):
        end = path.index('"', 1)
        return path[1:end], path[end + 1 :].lstrip(".")
    for t in sorted(topics, key=len, reverse=True):
        if path.startswith(t + "."):
            return t, path[len(t) + 1 :]
    raise SystemExit(f"plot path {path!r}: no recorded topic is a prefix of it")


TOKEN = re.compile(r'([A-Za-z_][A-Za-z0-9_]*)((?:\[[^\]]*\]|\{[^}]*\})*)')


def resolve(values, field_path):
    """All values the field path reaches from each of `values`."""
    for part in field_path.split(".") if field_path else []:
        m = TOKEN.fullmatch(part)
        if not m:
            raise SystemExit(f"cannot parse {part!r}")
        name, mods = m.group(1), m.group(2)
        values = [v[name] for v in values if isinstance(v, dict) and name in v]
        for mod in re.findall(r'\[[^\]]*\]|\{[^}]*\}', mods):
            if mod == "[:]":
                values = [x for v in values if isinstance(v, list) for x in v]
            elif mod.startswith("["):
                i = int(mod[1:-1])
                values = [v[i] for v in values if isinstance(v, list) and len(v) > i]
            else:
                key, want = re.fullmatch(r'\{(\w+)==("?)(.*)\2\}', mod).group(1, 3)
                values = [v for v in values if isinstance(v, dict) and str(v.get(key)) == want]
    return values


def filtered_absent(values, field_path):
    """For a path whose `{key==value}` filter selects nothing: `key==value` when the unfiltered
    elements exist and none has that value (e.g. `finger=="finger1"` in a two-finger grasp,
    whose finger 1 is parked and never touches), else None."""
    parts = field_path.split(".")
    for i, part in enumerate(parts):
        m = TOKEN.fullmatch(part)
        if not m:
            return None
        f = re.search(r'\{(\w+)==("?)(.*)\2\}', m.group(2))
        if not f:
            continue
        key, want = f.group(1, 3)
        head = ".".join(parts[:i] + [m.group(1) + m.group(2)[: f.start()]])
        found = resolve(values, head)
        if found and not any(isinstance(v, dict) and str(v.get(key)) == want for v in found):
            return f"{key}=={want}"
        return None
    return None


def check(layout, mcap_path, numeric):
    with open(mcap_path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        schemas = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        messages = {}
        for _, ch, msg in reader.iter_messages():
            messages.setdefault(ch.topic, []).append(json.loads(msg.data))
    frames = {m[k] for m in messages.get("/tf", []) for k in ("parent_frame_id", "child_frame_id")}
    config = layout["configById"]
    in_tree = set(leaves(layout["layout"]))
    if in_tree != set(config):
        raise SystemExit(f"layout tree {sorted(in_tree)} vs configured panels {sorted(config)}")
    for pid, cfg in config.items():
        kind = pid.split("!")[0]
        if kind == "3D":
            if cfg["followTf"] not in frames:
                raise SystemExit(f"{pid}: frame {cfg['followTf']!r} not in /tf ({sorted(frames)})")
            for t in cfg["topics"]:
                if schemas.get(t) != "foxglove.SceneUpdate":
                    raise SystemExit(f"{pid}: topic {t} is {schemas.get(t)}, not a foxglove.SceneUpdate")
        elif kind == "Plot":
            for p in cfg["paths"]:
                topic, field = split_topic(p["value"], schemas)
                if topic not in schemas:
                    raise SystemExit(f"{pid}: topic {topic!r} is not recorded")
                got = resolve(messages.get(topic, []), field)
                if not got:
                    who = filtered_absent(messages.get(topic, []), field)
                    if who is None:
                        raise SystemExit(f"{pid}: {p['value']!r} resolves to nothing in {mcap_path}")
                    print(f"note  {pid}: {who} never appears in {mcap_path} (a parked finger): {p['value']!r} is empty there")
                if any(isinstance(v, (int, float)) and not isinstance(v, bool) for v in got):
                    numeric.add(p["value"])
        elif kind == "Log":
            if schemas.get(cfg["topicToRender"]) != "foxglove.Log":
                raise SystemExit(f"{pid}: {cfg['topicToRender']} is not a foxglove.Log topic")
        else:
            raise SystemExit(f"{pid}: panel kind {kind} is not checked here")
    return len(config)


def main():
    layout_path, *mcaps = sys.argv[1:]
    with open(layout_path) as f:
        layout = json.load(f)
    numeric = set()
    for m in mcaps:
        n = check(layout, m, numeric)
        print(f"{layout_path}: {n} panels resolve against {m}")
    plotted = {p["value"] for pid, c in layout["configById"].items() if pid.startswith("Plot!") for p in c["paths"]}
    if plotted - numeric:
        raise SystemExit(f"plot paths with no number in any recording: {sorted(plotted - numeric)}")


if __name__ == "__main__":
    main()
