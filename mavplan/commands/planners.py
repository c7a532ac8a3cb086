"""`mavplan planners`: the registered planners and their parameters."""

from __future__ import annotations

import argparse
import dataclasses

from mavplan.humanize import number


def register(sub) -> None:
    p = sub.add_parser("planners", help="list the planners and their parameters",
                       description="List every registered planner with its parameters, defaults and ranges. "
                                   "Before a build, the memory its parameters need is estimated and refused if "
                                   "it exceeds what this machine has available. Set parameters in the scenario's `planners:` section or with "
                                   "`mavplan plan --param PLANNER.KEY=VALUE`.")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mavplan.planners import available, get_planner

    for name in available():
        cls = get_planner(name)
        print(f"{name}: {cls.summary}")
        own = vars(cls.Params).get("__annotations__", {})
        # the planner's own parameters first, then those it shares (base.AlternativeRoutes)
        for f in sorted(dataclasses.fields(cls.Params), key=lambda f: f.name not in own):
            meta = f.metadata
            limits = []
            if meta.get("choices"):
                limits.append("one of " + "|".join(map(str, meta["choices"])))
            if meta.get("minimum") is not None:
                limits.append(f">= {number(meta['minimum'])}")
            if meta.get("maximum") is not None:
                limits.append(f"<= {number(meta['maximum'])}")
            default = "auto" if f.default is None else f.default
            extra = f" ({', '.join(limits)})" if limits else ""
            print(f"  {f.name:<18} default {default!s:<8} {meta.get('doc', '')}{extra}")
        for preset, values in cls.presets.items():
            print(f"  preset {preset}: " + ", ".join(f"{k}={v}" for k, v in values.items()))
    return 0
