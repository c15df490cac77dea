#!/usr/bin/env python3
"""Copy a MuJoCo Menagerie robot folder without its meshes, so that MuJoCo 2.2.2 loads it.

    python3 scripts/strip-meshes.py IN_DIR OUT_DIR

Every .xml file of IN_DIR is written to OUT_DIR (which must not exist yet, or be empty) with:
- each <mesh> asset removed;
- each <geom> that is a mesh removed: one with a `mesh` attribute, or whose type (its own, or
  inherited from its class, its body's childclass and their parent classes) is "mesh";
- integrator="implicitfast" (MuJoCo 2.3.3 and later) replaced by "implicit", which 2.2.2 knows.
Nothing else changes: bodies, joints, <inertial>s, actuators, tendons, equalities, keyframes and
the other geoms stay as they are. The dynamics of a Menagerie robot come from its <inertial>
elements, so removing the meshes removes what is drawn and what collides, not what moves.
Other files (textures, ...) are copied unchanged. What was removed is printed per file.

Standard library only. Exit status 2 with a message naming the path for bad input.
"""

import os
import shutil
import sys
import xml.etree.ElementTree as ET


def fail(message):
    print(f"strip-meshes: {message}", file=sys.stderr)
    sys.exit(2)


def default_classes(root):
    """{class name: (geom type or None, parent class name or None)} of every <default>."""
    classes = {}

    def walk(node, parent):
        name = node.get("class", "main")
        geom = node.find("geom")
        classes[name] = (geom.get("type") if geom is not None else None, parent)
        for child in node.findall("default"):
            walk(child, name)

    for top in root.findall("default"):
        walk(top, None)
    return classes


def class_type(classes, name):
    """The geom type class `name` gives (through its parents), or None."""
    seen = set()
    while name is not None and name not in seen:
        seen.add(name)
        gtype, parent = classes.get(name, (None, None))
        if gtype is not None:
            return gtype
        name = parent
    return None


def strip_bodies(node, classes, childclass, removed):
    """Removes the mesh geoms under `node` (a <worldbody> or <body>), counting them."""
    for child in list(node):
        if child.tag == "geom":
            cls = child.get("class", childclass)
            gtype = child.get("type") or class_type(classes, cls) or "sphere"
            if child.get("mesh") is not None or gtype == "mesh":
                node.remove(child)
                removed["mesh geoms"] += 1
        elif child.tag in ("body", "frame"):
            strip_bodies(child, classes, child.get("childclass", childclass), removed)


def strip(root):
    removed = {"mesh assets": 0, "mesh geoms": 0, "integrator": 0}
    classes = default_classes(root)
    for asset in root.findall("asset"):
        for mesh in asset.findall("mesh"):
            asset.remove(mesh)
            removed["mesh assets"] += 1
    for world in root.findall("worldbody"):
        strip_bodies(world, classes, "main", removed)
    for option in root.findall("option"):
        if option.get("integrator") == "implicitfast":
            option.set("integrator", "implicit")
            removed["integrator"] += 1
    return removed


def main(argv):
    if len(argv) != 3:
        fail("usage: strip-meshes.py IN_DIR OUT_DIR")
    src, out = argv[1], argv[2]
    if not os.path.isdir(src):
        fail(f"{src}: not a directory (expected a robot folder with .xml files)")
    if os.path.islink(out):
        fail(f"{out}: is a symbolic link; give a new directory")
    if os.path.exists(out) and (not os.path.isdir(out) or os.listdir(out)):
        fail(f"{out}: exists and is not an empty directory; give a new one (nothing is overwritten)")
    if os.path.realpath(out) == os.path.realpath(src):
        fail(f"{out}: is the input directory; give a new one")
    names = sorted(os.listdir(src))
    xmls = [n for n in names if n.endswith(".xml") and os.path.isfile(os.path.join(src, n))]
    if not xmls:
        fail(f"{src}: no .xml file in it")
    os.makedirs(out, exist_ok=True)
    for name in names:
        path = os.path.join(src, name)
        if name in xmls:
            parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
            try:
                tree = ET.parse(path, parser=parser)
            except ET.ParseError as e:
                fail(f"{path}: not XML: {e}")
            if tree.getroot().tag != "mujoco":
                fail(f"{path}: the root element is <{tree.getroot().tag}>, expected <mujoco>")
            removed = strip(tree.getroot())
            tree.write(os.path.join(out, name), encoding="unicode")
            what = ", ".join(f"{v} {k}" for k, v in removed.items() if v and k != "integrator")
            if removed["integrator"]:
                what += (", " if what else "") + 'integrator "implicitfast" -> "implicit"'
            print(f"{name}: {what or 'nothing to remove'}")
        elif os.path.isfile(path) and not os.path.islink(path):
            shutil.copyfile(path, os.path.join(out, name))
    print(f"written to {out}")


if __name__ == "__main__":
    main(sys.argv)
