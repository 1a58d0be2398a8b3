"""Regenerate generatedSchema.usda and plugInfo.json from schema.usda.

    .venv/bin/python schemas/generate.py [OUTDIR]     # default: this folder

Runs OpenUSD's usdGenSchema (codeless: skipCodeGeneration), then makes the plugInfo.json usable
as it stands: the build-system placeholders become paths relative to this folder, and a second
plugin entry declares the Python validators (module ``usdies.usd.validators``) so any USD
application that loads this folder finds them. A test regenerates into a temporary folder and
requires no difference from the committed files.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent


def plugin_validators() -> dict[str, object]:
    """plugInfo.json's Validators entry, from usdies.usd.schema (the one list)."""
    from usdies.usd.schema import TYPE_NAME, VALIDATOR_KEYWORD, VALIDATORS

    info: dict[str, object] = {}
    for v in VALIDATORS:
        # a check that must see prims whatever their type has no schemaTypes filter
        info[v.name] = {"doc": v.doc} if v.any_prim else {"doc": v.doc,
                                                          "schemaTypes": [TYPE_NAME]}
    info["keywords"] = [VALIDATOR_KEYWORD]
    return info


def generate(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, "-m", "pxr.Usd.usdGenSchema", str(HERE / "schema.usda"),
                        tmp], check=True, capture_output=True)
        shutil.copyfile(Path(tmp) / "generatedSchema.usda", out / "generatedSchema.usda")
        info = json.loads("\n".join(line for line in (Path(tmp) / "plugInfo.json").read_text()
                                    .splitlines() if not line.lstrip().startswith("#")))
    from usdies.usd.schema import VALIDATOR_PLUGIN

    (plugin,) = info["Plugins"]
    plugin.update({"LibraryPath": "", "ResourcePath": ".", "Root": "."})
    info["Plugins"].append({
        "Type": "python",
        "Name": VALIDATOR_PLUGIN,  # no Root: two plugins may not share one
        "Info": {"Validators": plugin_validators()},
    })
    (out / "plugInfo.json").write_text(json.dumps(info, indent=4, sort_keys=True) + "\n")


if __name__ == "__main__":
    generate(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
