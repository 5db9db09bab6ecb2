"""Write the learned layer's labelled examples from the blind set's dev split.

    .venv/bin/python bench/learned_examples.py

``nlp/data/condition_examples.json``: for every terrain, hazard and localisation fact of
``tests/data/rationale_blind_dev.jsonl`` the sentence and the condition it states, and for every
sentence with nothing to extract (or only an ``other`` note) the sentence as a negative example.
The frozen held-out split is never read.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEV = ROOT / "tests" / "data" / "rationale_blind_dev.jsonl"
OUT = ROOT / "nlp" / "data" / "condition_examples.json"
KIND = {"terrain": "terrain", "hazard": "hazard", "localization": "hazard"}


def main() -> int:
    examples: list[dict[str, str]] = []
    for line in DEV.read_text(encoding="utf-8").splitlines():
        if not line.strip():
            continue
        d = json.loads(line)
        facts = d.get("facts", [])
        if all(f["category"] == "other" for f in facts):
            examples.append({"kind": "none", "object": "", "text": d["text"]})
            continue
        for f in facts:
            if f["category"] in KIND and f.get("object"):
                examples.append(
                    {"kind": KIND[f["category"]], "object": f["object"], "text": d["text"]}
                )
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(examples, indent=0, ensure_ascii=False) + "\n", encoding="utf-8")
    sys.stdout.write(f"{len(examples)} examples -> {OUT.relative_to(ROOT)}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
