"""OSR and SR of guided and RS per main scene, the paper's protocol beside what grasp_server returns.

    python bench/plot_ranked.py   # -> docs/images/ranked_osr.png, docs/images/ranked_sr.png

Reads docs/results/bench_<arm>_<scene>.json (every sample judged) and bench_<arm>_<scene>_ranked.json
(the 10 of 40 candidates grasp_server would return; bench/arm_aware_campaign.sh 220 ranked).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PAIRS = (("ur5", "s1"), ("ur5", "s2"), ("ur5", "s3"), ("ur5", "b"), ("ur5", "r"), ("panda", "s1"), ("panda", "s4"))
RANKED = {"guided": "guided[fit_keeps_feasibility=true]", "rs": "rs[fit_keeps_feasibility=true]"}


def main() -> int:
    sys.path.insert(0, str(REPO))
    from armaware_ros.evaluation.plots import plot_protocols

    results = REPO / "docs" / "results"
    missing = [f"bench_{a}_{s}{t}.json" for a, s in PAIRS for t in ("", "_ranked")
               if not (results / f"bench_{a}_{s}{t}.json").is_file()]
    if missing:
        raise SystemExit(f"missing in {results}: {', '.join(missing)} "
                         "(bench/arm_aware_campaign.sh 220 guided / ranked)")
    for metric, target in (("OSR", 90.0), ("SR", None)):  # issue 6's OSR bar; SR has none
        rows = []
        for arm, scene in PAIRS:
            every = json.loads((results / f"bench_{arm}_{scene}.json").read_text())["methods"]
            ranked = json.loads((results / f"bench_{arm}_{scene}_ranked.json").read_text())["methods"]
            rows.append((f"{arm} {scene.upper()}", {m: every[m][metric] for m in RANKED},
                         {m: ranked[label][metric] for m, label in RANKED.items()}))
        print(plot_protocols(rows, metric, REPO / "docs" / "images" / f"ranked_{metric.lower()}.png", target))
    return 0


if __name__ == "__main__":
    sys.exit(main())
