"""The validation table of docs/validation_cwru.md from validate.json.
Run: python3 scripts/cwru_table.py OUT/validate.json"""
import json
import sys

d = json.load(open(sys.argv[1]))
f = lambda v, p=3: "–" if v is None else f"{v:.{p}g}"      # noqa: E731
print("| record | fault | RMS g m / s | kurtosis m / s | crest m / s | 2–4 kHz share m / s | "
      "kurtogram band m / s, Hz | jitter % m / s | verdict m / s | classifier |")
print("|---|---|---|---|---|---|---|---|---|---|")
pred = (d.get("classifier") or {}).get("predictions", {})
for r in d["records"]:
    m, s = r["measured"], r["simulated"]
    j = lambda x: None if x["jitter"] is None else 100 * x["jitter"]      # noqa: E731
    b = lambda x: f"{x['band'][0]:.0f}–{x['band'][1]:.0f}"              # noqa: E731
    star = "**" if r["file"] in (
        "12k_Drive_End_IR007_1_106.mat", "12k_Drive_End_IR007_2_107.mat",
        "12k_Drive_End_IR014_1_170.mat", "12k_Drive_End_IR021_1_210.mat",
        "12k_Drive_End_OR007@6_1_131.mat", "12k_Drive_End_OR007@6_2_132.mat",
        "12k_Drive_End_OR007@3_1_145.mat", "12k_Drive_End_OR021@6_1_235.mat",
        "12k_Fan_End_OR007@6_1_295.mat") else ""
    print(f"| {star}{r['file'].replace('12k_', '').replace('.mat', '')}{star} | {r['fault']} | "
          f"{f(m['rms'])} / {f(s['rms'])} | {f(m['kurtosis'])} / {f(s['kurtosis'])} | "
          f"{f(m['crest'])} / {f(s['crest'])} | {m['band_energy']['2-4k']:.2f} / "
          f"{s['band_energy']['2-4k']:.2f} | {b(m)} / {b(s)} | {f(j(m), 2)} / {f(j(s), 2)} | "
          f"{m['verdict']['fault']} / {s['verdict']['fault']} | {pred.get(r['file'], '–')} |")
print()
print("summary:", json.dumps(d["summary"]["clear_checks"]))
c = d.get("classifier")
if c:
    print("classifier:", c["accuracy"], c["clear_right"], "/", c["clear_n"], json.dumps(c["confusion"]))
    print("selection:", json.dumps(c["trained_on"]["selection"]["mean_transfer"]))
