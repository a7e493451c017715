"""Writing what the measured-test commands produce: a replay (the model's signals on the test's
time base, itself a measured test) and a calibration (the fitted vehicle and its report)."""

from __future__ import annotations

from pathlib import Path

import yaml

from skidsteer_env.io import atomic_path, save_figure, write_csv, write_json
from skidsteer_env.measured.calibrate import Calibration, trust_lines
from skidsteer_env.measured.replay import Replay
from skidsteer_env.measured.spec import SIGNALS_FILE, TEST_FILE
from skidsteer_env.runfile.commands import COMMAND_CHANNELS, EXACT_COLUMNS


def write_replay(out: Path, rep: Replay) -> Path:
    """``signals.csv`` (the model, on the test's times, with the test's command columns),
    ``test.yaml`` (the test's, renamed) and ``replay.json`` into ``out``."""
    test = rep.test
    columns = dict(rep.signals)
    for name in COMMAND_CHANNELS:
        if name in test.columns:
            columns[name] = test.columns[name][: len(rep.time)]
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / SIGNALS_FILE, columns, exact=EXACT_COLUMNS)
    spec = test.spec.model_dump(mode="json", exclude_none=True)
    spec["name"] = f"{test.name} (model)"
    if test.spec.vehicle.endswith((".yaml", ".yml")):
        spec["vehicle"] = test.vehicle_ref()
    with atomic_path(out / TEST_FILE) as tmp:
        tmp.write_text(yaml.safe_dump(spec, sort_keys=False))
    write_json(
        out / "replay.json",
        {
            "test": test.name,
            "vehicle": rep.vehicle,
            "samples": len(rep.time),
            "runtime_s": rep.runtime_s,
            "unknown_columns": rep.unknown,
            "energy": rep.energy,
        },
    )
    return out


def vehicle_yaml(vehicle, header: list[str]) -> str:
    """A complete vehicle as YAML, with ``header`` lines as comments on top."""
    body = yaml.safe_dump(vehicle.model_dump(mode="json"), sort_keys=False)
    return "".join(f"# {line}\n" for line in header) + body


def write_calibration(out: Path, cal: Calibration) -> Path:
    """``vehicle.yaml`` (the input vehicle with the fitted values), ``report.json`` and
    ``report.md`` into ``out``."""
    header = ["Calibrated by skidsteer calibrate against: " + ", ".join(cal.gap)]
    header += [f"  {k} = {v:.6g} +- {cal.stderr[k]:.3g}" for k, v in cal.parameters.items()]
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(out / "vehicle.yaml") as tmp:
        tmp.write_text(vehicle_yaml(cal.vehicle, header))
    write_json(out / "report.json", cal.to_dict())
    lines = ["# Calibration", "", f"**{cal.verdict}**", ""]
    lines += ["| parameter | value | stderr | 95% interval | bounds |", "|---|---|---|---|---|"]
    for k, v in cal.parameters.items():
        lo, hi = cal.bounds[k]
        a, b = cal.interval[k]
        lines.append(
            f"| {k} | {v:.6g} | {cal.stderr[k]:.3g} | [{a:.6g}, {b:.6g}] | [{lo:g}, {hi:g}] |"
        )
    lines += trust_lines(cal)
    lines += [
        "",
        "Correlations:",
        "",
        "| | " + " | ".join(cal.parameters) + " |",
        "|---|" + "---|" * len(cal.parameters),
    ]
    for a, row in cal.correlation.items():
        lines.append(f"| {a} | " + " | ".join(f"{row[b]:.3f}" for b in cal.parameters) + " |")
    lines += ["", "| test | gap before | gap after |", "|---|---|---|"]
    for name, g in cal.gap.items():
        lines.append(f"| {name} | {g['before']:.4g} | {g['after']:.4g} |")
    for a, b in cal.confounded:
        lines += [
            "",
            f"{a} and {b} are confounded in these tests (correlation "
            f"{cal.correlation[a][b]:.3f}): add a test that moves them differently.",
        ]
    if cal.at_bound:
        lines += ["", f"At a bound (widen it, or the model lacks something): {cal.at_bound}"]
    with atomic_path(out / "report.md") as tmp:
        tmp.write_text("\n".join(lines) + "\n")
    return out


def _residual_figure(name: str, before, after, path: Path) -> bool:
    """The normalised residuals of a test's worst channels before and after (one PNG); False
    (nothing written) for a test with no time series (targets only)."""
    import matplotlib.pyplot as plt

    worst = sorted(before.channels.values(), key=lambda m: -m.nrmse)[:6]
    if not worst:
        return False
    fig, axes = plt.subplots(
        len(worst), 1, figsize=(10, 1.8 * len(worst) + 0.8), sharex=True, squeeze=False
    )
    t = before.time
    for ax, m in zip(axes[:, 0], worst, strict=True):
        ax.plot(t, before.residuals[m.name], color="C3", lw=0.8, label="before")
        if m.name in after.residuals:
            ax.plot(after.time, after.residuals[m.name], color="C2", lw=0.8, label="after")
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_ylabel(f"{m.name}\n(model - meas.) / spread", fontsize=7)
    axes[0, 0].legend(fontsize=8)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(f"{name}: gap {before.gap:.3g} -> {after.gap:.3g}")
    save_figure(fig, path)
    return True


def _plus_minus(stderr: float | None) -> str:
    return "" if stderr is None else f" +- {stderr:.2g}"


def write_discovery(out: Path, found) -> Path:
    """``report.json``, ``report.md``, ``vehicle.yaml`` (when an effect is named), the
    comparison of every test with the model as it was, and residual plots before and after."""
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "report.json", found.to_dict())
    if found.vehicle is not None:
        header = [
            f"skidsteer discover named {found.named_effect}: "
            + ", ".join(f"{k} = {v:.6g}" for k, v in found.parameters.items())
        ]
        with atomic_path(out / "vehicle.yaml") as tmp:
            tmp.write_text(vehicle_yaml(found.vehicle, header))
    from skidsteer_env.measured.report import markdown

    lines = [f"# discover: {found.named_effect}", ""]
    if found.parameters:
        lines += [f"- {k} = {v:.6g}" for k, v in found.parameters.items()]
    lines += ["", *(line.strip() for line in found.summary()), "",
              f"Selection: {found.criterion}.", ""]  # fmt: skip
    lines += [
        "| candidate | BIC | holdout gain | status | size | why |",
        "|---|---|---|---|---|---|",
    ]
    for c in found.candidates:
        size = ", ".join(f"{k.split('.')[-1]} {v:.4g}" + _plus_minus(c["stderr"].get(k))
                         for k, v in c["parameters"].items())  # fmt: skip
        score = "-" if c["score"] is None else f"{c['score']:.5g}"
        gain = "-" if c["holdout_gain"] is None else f"{c['holdout_gain']:.4g}"
        lines.append(f"| {c['effect']} | {score} | {gain} | {c['status']} | {size} "
                     f"| {c['reason']} |")  # fmt: skip
    lines += ["", "| tests | gap before | gap after | noise floor |", "|---|---|---|---|"]
    for kind in ("train", "holdout"):
        g = found.gap.get(kind)
        if g is not None:
            lines.append(
                f"| {kind} | {g['before']:.4g} | {g['after']:.4g} | {found.noise_floor[kind]:.4g} |"
            )
    for kind, comps in found.comparisons.items():
        for test, before, after in zip(
            found.tests[kind], comps["before"], comps["after"], strict=True
        ):
            slug = test.name.replace(" ", "_").replace("/", "_")
            if _residual_figure(test.name, before, after, out / f"residuals_{kind}_{slug}.png"):
                lines += ["", f"![{test.name}](residuals_{kind}_{slug}.png)"]
            with atomic_path(out / f"compare_{kind}_{slug}.md") as tmp:
                tmp.write_text(markdown(before))
    with atomic_path(out / "report.md") as tmp:
        tmp.write_text("\n".join(lines) + "\n")
    return out
