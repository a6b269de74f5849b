#!/usr/bin/env python3
"""Writes a URDF without its mesh geometry: drops every <visual> element and every
<collision> whose geometry is a mesh (collision primitives stay). Used to make the
third-party hand fixtures in this folder from the dex-urdf collection:

    strip_meshes.py IN.urdf OUT.urdf
"""
import re
import sys

text = open(sys.argv[1], encoding="utf-8").read()
text = re.sub(r"[ \t]*<visual\b.*?</visual>[ \t]*\n", "", text, flags=re.S)
text = re.sub(r"[ \t]*<collision\b(?:(?!</collision>).)*?<mesh\b.*?</collision>[ \t]*\n", "",
              text, flags=re.S)
open(sys.argv[2], "w", encoding="utf-8").write(text)
