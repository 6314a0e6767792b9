"""rqf-report --videos: one short clip per algorithm and phase, made by rqf-render from each algorithm's best
run (the highest final test after the malfunction; the first seed when none has one yet).

videos/<label>-before.mp4 and videos/<label>-after.mp4, one greedy episode each, the broken leg in red. A
clip that cannot be made (no EGL on this machine, no pre-malfunction policy kept by an older run) becomes a
note, not a failure of the report."""

import os
import subprocess


def best_run(runs):
    """The run to show: the best final test after the malfunction, else the first seed's."""
    tested = [r for r in runs if r.final_test(1) is not None]
    if tested:
        return max(tested, key=lambda r: r.final_test(1).mean_return)
    return sorted(runs, key=lambda r: r.seed)[0]


def write_videos(groups, out_dir, render_binary, notes, seed=1, timeout_s=900):
    """Renders the clips; returns the paths written. Failures are appended to `notes`."""
    if not os.path.isfile(render_binary):
        notes.append(f"videos: no rqf-render at {render_binary} (configure with -DRQF_RENDER=ON)")
        return []
    os.makedirs(out_dir, exist_ok=True)
    written = []
    for label, runs in groups.items():
        run = best_run(runs)
        for phase in ("before", "after"):
            if phase == "after" and not run.malfunctions:
                continue
            path = os.path.join(out_dir, f"{label.lower()}-{phase}.mp4")
            argv = [render_binary, "--run-dir", run.run_dir, "--phase", phase, "--episodes", "1",
                    "--seed", str(seed), "--out", path, "--log-level", "warn"]
            try:
                done = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                      timeout=timeout_s)
            except subprocess.TimeoutExpired:
                notes.append(f"videos: {label} {phase}: rqf-render ran past {timeout_s} s")
                continue
            if done.returncode != 0:
                reason = (done.stderr.strip().splitlines() or ["no message"])[-1]
                notes.append(f"videos: {label} {phase} ({run.run_dir}): {reason}")
                continue
            written.append(path)
    return written
