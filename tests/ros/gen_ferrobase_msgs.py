#!/usr/bin/python3
"""Generates ferrobase_msgs for Python with Debian's ROS 1 tools, as catkin would: actionlib's
genaction.py splits msg/ferrobase_msgs/action/Fetch.action into .msg files, genpy turns those into
the package ferrobase_msgs.msg under OUT. Prints JSON: for each type its genmsg md5sum, genpy's
_md5sum and _full_text, and whether genaction's .msg equals the vendored one byte for byte.

usage: gen_ferrobase_msgs.py REPO OUT"""
import json
import os
import subprocess
import sys

import genmsg
import genmsg.msg_loader
import genpy.generator

GENACTION = "/usr/lib/actionlib_msgs/genaction.py"


def main():
    repo, out = sys.argv[1], sys.argv[2]
    pkg_dir = os.path.join(repo, "msg", "ferrobase_msgs")
    gen_msg_dir = os.path.join(out, "genaction")
    subprocess.run([sys.executable, GENACTION, os.path.join(pkg_dir, "action", "Fetch.action"), "-o", gen_msg_dir],
                   check=True, stdout=subprocess.DEVNULL)
    names = sorted(f[:-4] for f in os.listdir(gen_msg_dir) if f.endswith(".msg"))
    vendored = sorted(f[:-4] for f in os.listdir(os.path.join(pkg_dir, "msg")) if f.endswith(".msg"))
    search = {"ferrobase_msgs": [gen_msg_dir]}
    for dep in ("std_msgs", "geometry_msgs", "actionlib_msgs"):
        search[dep] = ["/usr/share/%s/msg" % dep]
    py_dir = os.path.join(out, "py", "ferrobase_msgs", "msg")
    os.makedirs(py_dir, exist_ok=True)
    files = [os.path.join(gen_msg_dir, n + ".msg") for n in names]
    gen = genpy.generator.MsgGenerator()
    rc = gen.generate_messages("ferrobase_msgs", files, py_dir, search)
    if rc:
        sys.exit("genpy failed: %d" % rc)
    # The package's __init__ files, as genpy's generate_initpy does for catkin.
    with open(os.path.join(out, "py", "ferrobase_msgs", "__init__.py"), "w") as f:
        f.write("")
    with open(os.path.join(py_dir, "__init__.py"), "w") as f:
        f.write("".join("from ._%s import *\n" % n for n in names))
    sys.path.insert(0, os.path.join(out, "py"))
    import importlib
    mod = importlib.import_module("ferrobase_msgs.msg")
    ctx = genmsg.MsgContext.create_default()
    result = {"names": names, "vendored": vendored, "types": {}}
    for n in names:
        full = "ferrobase_msgs/" + n
        spec = genmsg.msg_loader.load_msg_by_type(ctx, full, search)
        genmsg.msg_loader.load_depends(ctx, spec, search)
        cls = getattr(mod, n)
        with open(os.path.join(gen_msg_dir, n + ".msg")) as f:
            generated = f.read()
        vendored_path = os.path.join(pkg_dir, "msg", n + ".msg")
        same = os.path.exists(vendored_path) and open(vendored_path).read() == generated
        result["types"][full] = {
            "genmsg_md5": genmsg.compute_md5(ctx, spec),
            "md5": cls._md5sum,
            "type": cls._type,
            "full_text": cls._full_text,
            "same_as_vendored": same,
        }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
