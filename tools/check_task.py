"""Developer check of one task page straight through Playwright (no gym env).

Usage: python tools/check_task.py TASK [--seeds N] [--screenshot out.png]
Runs the oracle on N seeds and reports successes, page errors, the largest
element count seen, and the instruction of the first seeds.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from playwright.sync_api import sync_playwright

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from browser_env.browser import ORIGIN, Sandbox, launch_browser, new_context  # noqa: E402


def main() -> None:
    """Run the check."""
    ap = argparse.ArgumentParser()
    ap.add_argument("task")
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--screenshot")
    args = ap.parse_args()
    root = Path(__file__).resolve().parents[1] / "miniwob_html"
    with sync_playwright() as p:
        browser = launch_browser(p)
        ctx = new_context(browser, Sandbox({"/miniwob": root}))
        page = ctx.new_page()
        errors: list[str] = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(f"{ORIGIN}/miniwob/tasks/{args.task}.html")
        ok = 0
        biggest = 0
        opts = {"cap": 1000}
        for seed in range(args.seeds):
            r = page.evaluate("([s,o])=>__qweb.reset(s,{},o)", [seed, opts])
            fields = r["instruction"]["fields"]
            biggest = max(biggest, len(r["dom"]["elements"]))
            if seed < 3:
                print(seed, json.dumps(r["instruction"]))
            status = r["status"]
            for _ in range(60):
                a = page.evaluate("()=>__qweb.oracleAction(null,true)")
                if a is None:
                    break
                text = fields[a["field"]][1] if a["field"] >= 0 else ""
                s = page.evaluate("([a,o])=>__qweb.step(a,o)", [dict(a, text=text), opts])
                biggest = max(biggest, len(s["dom"]["elements"]))
                if s["invalid"]:
                    print("seed", seed, "invalid oracle action:", s["invalid"])
                status = s["status"]
                if status["done"]:
                    break
            ok += bool(status["done"] and status["success"])
            if not (status["done"] and status["success"]):
                print("seed", seed, "oracle failed:", status, fields)
            if seed == 0 and args.screenshot:
                page.screenshot(path=args.screenshot)
        print(f"oracle success {ok}/{args.seeds}; largest tree {biggest} elements; page errors {errors[:5]}")


if __name__ == "__main__":
    main()
