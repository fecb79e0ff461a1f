#!/usr/bin/env python3
"""Runs a recipe of docs/scale-out.md as written.

Usage: run_recipe.py DOC OBSTAB NAME

The document marks its recipes with HTML comments before fenced code blocks:

  <!-- recipe-file: NAME FILE -->   the block is written to FILE in the recipe's directory
  <!-- recipe-run: NAME -->         the block is run there with bash -euo pipefail

All files of NAME are written, then its run block is run in a fresh temporary directory with the
directory of OBSTAB first on PATH (the recipes call `obstab`). The run block checks its own result
(the recipes end with cmp against the unsharded run). Exit status: the block's.
"""
import os
import re
import subprocess
import sys
import tempfile


def blocks(text, name):
    files, run = {}, None
    pattern = re.compile(r"<!-- recipe-(file|run): (\S+)(?: (\S+))? -->\s*\n```[a-z]*\n(.*?)\n```", re.S)
    for kind, recipe, file_name, body in pattern.findall(text):
        if recipe != name:
            continue
        if kind == "file":
            files[file_name] = body + "\n"
        else:
            run = body + "\n"
    return files, run


def main():
    doc, obstab, name = sys.argv[1:4]
    with open(doc, encoding="utf-8") as f:
        files, run = blocks(f.read(), name)
    if run is None:
        print(f"{doc}: no recipe-run block named {name}", file=sys.stderr)
        return 1
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(os.path.realpath(obstab)) + os.pathsep + env.get("PATH", "")
    with tempfile.TemporaryDirectory(prefix=f"obstab_recipe_{name}_") as tmp:
        os.chmod(tmp, 0o755)
        for file_name, body in files.items():
            path = os.path.join(tmp, file_name)
            with open(path, "w", encoding="utf-8") as f:
                f.write(body)
            os.chmod(path, 0o755)
        result = subprocess.run(["bash", "-euo", "pipefail", "-c", run], cwd=tmp, env=env, timeout=300)
        if result.returncode == 0:
            print(f"recipe {name}: ok")
        return result.returncode


if __name__ == "__main__":
    sys.exit(main())
