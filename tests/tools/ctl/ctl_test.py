#!/usr/bin/python3
"""rqf-ctl against a real run (rqf-launch: the learner, 2 train actors and 1 eval actor as processes over DDS):
a bad command exits 2 and changes nothing; a malfunction breaks the leg once however often it is sent, and the
actors apply it (the learner's recent actions of that leg fall to zero); a graph command changes c_j in learner.csv; a pause holds the env-step count and resume lets it
go on; checkpoint writes one; stop ends the run, resumable. Every wait is bounded.

Environment (set by CTest): RQF_LAUNCH, RQF_CTL, RQF_SOURCE_DIR."""

import csv
import json
import os
import shutil
import subprocess
import tempfile
import time
import unittest

LAUNCH = os.environ.get("RQF_LAUNCH", "")
CTL = os.environ.get("RQF_CTL", "")
SMOKE = os.path.join(os.environ.get("RQF_SOURCE_DIR", "."), "configs", "smoke.textproto")
# A domain of its own, so that a test running beside it (ctest -j) never meets this run.
DOMAIN = 150 + os.getpid() % 60


def wait_for(what, condition, timeout_s):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.2)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


class CtlTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="rqf_ctl_")
        cls.run_dir = os.path.join(cls.work, "run")
        # The smoke run without its scheduled malfunction, and long enough to outlast the test.
        cls.launch = subprocess.Popen(
            [LAUNCH, "--config", SMOKE, "--run-dir", cls.run_dir, "--dds-domain", str(DOMAIN), "--no-progress",
             "--set", "schedule.event=[]", "--set", "total_training_episodes=1000000"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        wait_for("the learner's endpoint file", lambda: os.path.isfile(os.path.join(cls.run_dir, "dds-endpoint.txt")),
                 120)
        wait_for("20 training episodes", lambda: cls.status_of_run().get("global_episodes", 0) >= 20, 120)

    @classmethod
    def tearDownClass(cls):
        if cls.launch.poll() is None:
            cls.launch.terminate()
            try:
                cls.launch.communicate(timeout=60)
            except subprocess.TimeoutExpired:
                cls.launch.kill()
                cls.launch.communicate()
        shutil.rmtree(cls.work, ignore_errors=True)

    @classmethod
    def ctl(cls, *argv, timeout_s=20):
        out = subprocess.run([CTL, "--run-dir", cls.run_dir, "--timeout-s", str(timeout_s), *argv],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=timeout_s + 30)
        lines = [line for line in out.stdout.splitlines() if line.startswith('{"event":"reply"')]
        return out.returncode, (json.loads(lines[-1]) if lines else None), out.stderr

    @classmethod
    def status_of_run(cls):
        rc, reply, _ = cls.ctl("status")
        return reply["status"] if rc == 0 and reply else {}

    def events(self):
        with open(os.path.join(self.run_dir, "events.csv"), newline="") as f:
            return list(csv.DictReader(f))

    def test_1_a_bad_command_exits_2_and_changes_nothing(self):
        before = self.status_of_run()
        rc, reply, _ = self.ctl("malfunction", "--agent", "7", "--mode", "zero_action")
        self.assertEqual(rc, 2)
        self.assertEqual(reply["result"], "rejected")
        self.assertIn("agent 7 is not an agent", reply["message"])
        rc, reply, _ = self.ctl("graph", "--edges", "0:1:1.5")
        self.assertEqual((rc, reply["result"]), (2, "rejected"))
        self.assertIn("weight 1.5", reply["message"])
        rc, reply, _ = self.ctl("--run-id", "not-this-run", "status")
        self.assertEqual(rc, 2)
        self.assertIn("for run 'not-this-run'", reply["message"])
        rc, reply, stderr = self.ctl("malfunction", "--agent", "1", "--mode", "bogus")
        self.assertEqual((rc, reply), (2, None))  # refused before anything was sent
        self.assertIn("--mode 'bogus'", stderr)
        after = self.status_of_run()
        self.assertEqual(after["malfunctions"], before["malfunctions"])
        self.assertEqual(after["phase"], before["phase"])
        self.assertEqual(after["graph"], before["graph"])
        rejected = [e for e in self.events() if e["result"] == "rejected"]
        self.assertEqual(len(rejected), 3, rejected)

    def test_2_a_malfunction_is_applied_once_and_the_actors_break_the_leg(self):
        rc, first, _ = self.ctl("--command-id", "ctl-test-break", "malfunction", "--agent", "2", "--mode",
                                "zero_action")
        self.assertEqual((rc, first["result"]), (0, "applied"), first)
        self.assertEqual(first["status"]["malfunctions"], [{"agent": 2, "mode": "ZERO_ACTION"}])
        rc, again, _ = self.ctl("--command-id", "ctl-test-break", "malfunction", "--agent", "2", "--mode",
                                "zero_action")
        self.assertEqual((rc, again["result"]), (0, "duplicate"))
        self.assertEqual(again["status"]["phase"], first["status"]["phase"], "applied once")
        rows = [e for e in self.events() if e["command_id"] == "ctl-test-break"]
        # rqf-ctl sends a command again each second until the learner replies, so a loaded machine may log more
        # than one duplicate; the first copy is the one applied, every later one a duplicate.
        self.assertEqual(rows[0]["result"], "applied", rows)
        self.assertGreaterEqual(len(rows), 2, rows)
        self.assertEqual({e["result"] for e in rows[1:]}, {"duplicate"}, rows)
        self.assertEqual(rows[0]["request"], "malfunction agent 2 ZERO_ACTION")
        at = int(rows[0]["global_episode"])

        def broken_episodes():
            with open(os.path.join(self.run_dir, "train.csv"), newline="") as f:
                return [r for r in csv.DictReader(f) if int(r["global_episode"]) > at + 10 and r["malfunction"] == "1"]
        wait_for("training episodes played with the leg broken", broken_episodes, 60)

        def actors_logged():
            logs = os.path.join(self.run_dir, "logs")
            text = ""
            for name in (n for n in os.listdir(logs) if n.startswith("actor-train")):
                with open(os.path.join(logs, name)) as f:
                    text += f.read()
            return text.count("agent 2 malfunction zero_action from its next episode on") >= 2
        wait_for("both train actors to apply it", actors_logged, 30)

        # The actors record zeros for the broken leg: the learner's recent actions of agent 2 (an exponentially
        # weighted RMS over ~1,000 transitions) fall towards 0 while the other legs' stay.
        def recent_action_rms():
            rms = self.status_of_run().get("recent_action_rms", [])
            return rms if len(rms) == 4 and rms[2] < 1e-3 else None
        rms = wait_for("agent 2's recent actions at the learner to be zero", recent_action_rms, 60)
        self.assertTrue(all(rms[j] > 0.05 for j in (0, 1, 3)), rms)

    def test_3_a_graph_command_changes_the_team_weights_in_learner_csv(self):
        rc, reply, _ = self.ctl("graph", "--preset", "paper_after", "--agent", "2")
        self.assertEqual((rc, reply["result"]), (0, "applied"), reply)
        self.assertEqual(reply["status"]["graph"]["team_weights"], [4, 4, 0.4, 4])

        def last_row_diminishes_agent_2():
            with open(os.path.join(self.run_dir, "learner.csv"), newline="") as f:
                rows = list(csv.DictReader(f))
            return rows and abs(float(rows[-1]["c_2"]) - 0.4) < 1e-6 and float(rows[-1]["c_0"]) == 4.0
        wait_for("a learner.csv row with c_2 = 0.4", last_row_diminishes_agent_2, 60)

    def test_4_a_pause_holds_the_env_steps_and_resume_continues_them(self):
        rc, reply, _ = self.ctl("pause")
        self.assertEqual((rc, reply["result"]), (0, "applied"))
        self.assertTrue(reply["status"]["operator_paused"])
        time.sleep(2)  # what the actors were allowed before the pause arrives
        held = self.status_of_run()["env_steps"]
        time.sleep(2)
        self.assertEqual(self.status_of_run()["env_steps"], held, "no env step while paused")
        rc, reply, _ = self.ctl("resume")
        self.assertEqual((rc, reply["result"]), (0, "applied"))
        wait_for("env steps after resume", lambda: self.status_of_run().get("env_steps", 0) > held, 30)

    def test_5_a_checkpoint_command_writes_one(self):
        rc, reply, _ = self.ctl("checkpoint")
        self.assertEqual((rc, reply["result"]), (0, "applied"), reply)
        path = reply["message"].removeprefix("checkpoint ")
        self.assertTrue(os.path.isfile(path), path)
        self.assertTrue(path.startswith(os.path.join(self.run_dir, "checkpoints")))

    def test_6_stop_ends_the_run_resumably(self):
        rc, reply, _ = self.ctl("stop")
        self.assertEqual((rc, reply["result"]), (0, "applied"))
        out, err = self.launch.communicate(timeout=60)
        self.assertEqual(self.launch.returncode, 0, err[-3000:])
        final = json.loads([line for line in out.splitlines() if line.startswith('{"event":"final"')][-1])
        self.assertFalse(final["completed"])
        self.assertTrue(final["stopped_by_request"])
        # With the run gone, nobody answers: exit 1 after the timeout, having started over with a new DDS
        # participant every --rejoin-after-s (what gets a stalled DDS-Security handshake going again).
        rc, reply, stderr = self.ctl("--rejoin-after-s", "0.5", "status", timeout_s=2)
        self.assertEqual((rc, reply), (1, None))
        self.assertIn("a new DDS participant (2)", stderr)
        self.assertRegex(stderr, r"no learner matched .* within 2 s \(\d+ DDS participant\(s\)")


if __name__ == "__main__":
    unittest.main(verbosity=2, failfast=True)
