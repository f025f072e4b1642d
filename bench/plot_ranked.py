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
    every = {p: json.loads((results / f"bench_{p[0]}_{p[1]}.json").read_text()) for p in PAIRS}
    ranked = {p: json.loads((results / f"bench_{p[0]}_{p[1]}_ranked.json").read_text()) for p in PAIRS}
    protocols = {(r["grasps_per_object"], r["candidates_per_object"]) for r in ranked.values()}
    if len(protocols) != 1:
        raise SystemExit(f"the ranked runs judge different numbers of grasps of candidates: {sorted(protocols)}")
    (grasps, candidates), = protocols
    for metric, target in (("OSR", 90.0), ("SR", None)):  # issue 6's OSR bar; SR has none
        rows = [(f"{arm} {scene.upper()}", {m: every[arm, scene]["methods"][m][metric] for m in RANKED},
                 {m: ranked[arm, scene]["methods"][label][metric] for m, label in RANKED.items()})
                for arm, scene in PAIRS]
        print(plot_protocols(rows, metric, REPO / "docs" / "images" / f"ranked_{metric.lower()}.png",
                             f"{grasps} ranked of {candidates}", target))
    return 0


if __name__ == "__main__":
    sys.exit(main())
