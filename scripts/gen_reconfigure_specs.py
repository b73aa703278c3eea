#!/usr/bin/python3
"""Writes cfg/<Name>.yaml from cfg/source/<Name>.cfg by running each .cfg through Debian's
dynamic_reconfigure generator (parameter_generator_catkin), with its generate() replaced by a dump
of what a C++ node built from it publishes: groups, and parameters with their filled-in bounds and
enum edit_method strings. Run with /usr/bin/python3 (python3-dynamic-reconfigure).

Usage: gen_reconfigure_specs.py [OUT_DIR]   (default: cfg/ next to cfg/source/)"""
import glob
import json
import math
import os
import runpy
import sys

sys.dont_write_bytecode = True
from dynamic_reconfigure import parameter_generator_catkin as pgc  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "cfg")
SOURCE = os.path.join(ROOT, "source")


def conv(v):
    if v == "-std::numeric_limits<double>::infinity()":
        return -math.inf
    if v == "std::numeric_limits<double>::infinity()":
        return math.inf
    return v


def yv(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isinf(v):
            return ".inf" if v > 0 else "-.inf"
        return repr(v)
    return json.dumps(v, ensure_ascii=False)


def run(cfg_path):
    """The generator's view of one .cfg: (pkg, name, [groups], [(group id, param)])."""
    got = {}

    def fake_generate(self, pkgname, nodename, name):
        groups, params = [], []

        def walk(g):
            groups.append(g)
            for p in g.parameters:
                params.append((g.id, {k: conv(p[k]) for k in
                                      ("name", "type", "level", "description", "default", "min", "max", "edit_method")}))
            for c in g.groups:
                walk(c)

        walk(self.group)
        got.update(pkg=pkgname, name=name, groups=groups, params=params)
        return 0

    pgc.ParameterGenerator.generate = fake_generate
    pgc.id = 0
    sys.path.insert(0, os.path.dirname(cfg_path))
    argv = sys.argv
    sys.argv = [cfg_path, "/usr/share/dynamic_reconfigure", "/tmp", "/tmp", "/tmp"]
    try:
        runpy.run_path(cfg_path, run_name="__main__")
    except SystemExit:
        pass
    finally:
        sys.argv = argv
        sys.path.pop(0)
    return got


def render(g):
    out = ["# dynamic_reconfigure description of %s's %s.cfg, as its generator (parameter_generator_catkin)" % (g["pkg"], g["name"]),
           "# produces it: groups, and parameters in declaration order with their bounds filled in.",
           "# Written by scripts/gen_reconfigure_specs.py from cfg/source/%s.cfg; served by src/ros/reconfigure.rs." % g["name"],
           "name: " + g["name"], "groups:"]
    for gr in g["groups"]:
        out.append("  - {name: %s, type: %s, parent: %d, id: %d, state: %s}"
                   % (json.dumps(gr.name), json.dumps(gr.type), gr.parent, gr.id, yv(gr.state)))
    out.append("parameters:")
    for gid, p in g["params"]:
        out.append("  - name: " + p["name"])
        out.append("    type: " + p["type"])
        out.append("    level: %d" % p["level"])
        out.append("    description: " + json.dumps(p["description"], ensure_ascii=False))
        out.append("    default: " + yv(p["default"]))
        out.append("    min: " + yv(p["min"]))
        out.append("    max: " + yv(p["max"]))
        out.append("    group: %d" % gid)
        if p["edit_method"]:
            out.append("    edit_method: " + json.dumps(p["edit_method"], ensure_ascii=False))
    return "\n".join(out) + "\n"


def main():
    out_dir = sys.argv[1] if len(sys.argv) > 1 else ROOT
    for cfg in sorted(glob.glob(os.path.join(SOURCE, "*.cfg"))):
        g = run(os.path.abspath(cfg))
        with open(os.path.join(out_dir, g["name"] + ".yaml"), "w") as f:
            f.write(render(g))
        print(g["name"], len(g["params"]))


if __name__ == "__main__":
    main()
