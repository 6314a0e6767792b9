// The smoke run under DDS-Security, on loopback: deploy/security/make-pki.sh makes a CA, identities,
// signed governance and permissions and the per-role profiles; the learner and the actors use them (UDP or
// TCP only, simple discovery with the learner's host as initial peer, PKI-DH authentication, access control,
// AES-GCM encryption). Alongside the enrolled processes three intruders try to join the same domain and
// topics:
//   - an actor with no certificate at all (the actor's profile without its security properties);
//   - an actor with a certificate of the same CA whose permissions allow nothing;
//   - an actor with a certificate and permissions of another CA (its own, self-made PKI).
// None may get a sample into the learner (its accepted env steps are exactly the enrolled actors') or
// read the weights (none joins: each exits non-zero with no "joined" line). Commands (rqf-ctl) go through with
// the operator's identity only: one sent with an actor's gets no reply and changes nothing. All of it twice: over
// UDP and over TCP (make-pki.sh's default).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/transport/security_check.h"
#include "tests/integration/child_process.h"
#include "tests/integration/json_fields.h"

#ifndef RQF_LEARNER_BINARY
#error "RQF_LEARNER_BINARY must name the rqf-learner executable"
#endif
#ifndef RQF_ACTOR_BINARY
#error "RQF_ACTOR_BINARY must name the rqf-actor executable"
#endif
#ifndef RQF_CTL_BINARY
#error "RQF_CTL_BINARY must name the rqf-ctl executable"
#endif
#ifndef RQF_SOURCE_DIR
#error "RQF_SOURCE_DIR must name the source tree"
#endif

namespace rqf {
namespace {

using json_fields::JsonBool;
using json_fields::JsonInt;
using json_fields::JsonNumber;

using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = std::chrono::steady_clock;
using transport::testing::ChildProcess;

class SecurityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = std::filesystem::temp_directory_path() / ("rqf_security_" + std::to_string(getpid()) + "_" + name);
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    // This test's own domain and topic prefix: other runs on the machine stay apart.
    domain_ = 20 + int((getpid() * 13) % 200);
    prefix_ = "rqfsectest_" + std::to_string(getpid()) + "/";
  }
  void TearDown() override {
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }

  // Runs make-pki.sh into dir_/subdir; false with its output in *log on failure.
  bool MakePki(const std::string& subdir, const std::vector<std::string>& extra, std::string* log) const {
    std::string command = std::string(RQF_SOURCE_DIR) + "/deploy/security/make-pki.sh " +
                          (dir_ / subdir).string() + " --learner-host 127.0.0.1";
    for (const std::string& e : extra) command += " " + e;
    FILE* pipe = popen((command + " 2>&1").c_str(), "r");
    if (pipe == nullptr) return false;
    char buffer[512];
    while (std::fgets(buffer, sizeof(buffer), pipe) != nullptr) *log += buffer;
    return pclose(pipe) == 0;
  }

  std::vector<std::string> Flags(const std::string& profile) const {
    return {"--config",           std::string(RQF_SOURCE_DIR) + "/configs/smoke.textproto",
            "--dds-profile",      profile,
            "--dds-profiles-dir", std::string(RQF_SOURCE_DIR) + "/deploy/profiles",
            "--dds-domain",       std::to_string(domain_),
            "--dds-prefix",       prefix_};
  }
  std::vector<std::string> Actor(const std::string& profile, const std::string& role, int index,
                                 int wait_s) const {
    std::vector<std::string> args = {
        RQF_ACTOR_BINARY,      "--role", role, "--index", std::to_string(index), "--wait-for-learner-s",
        std::to_string(wait_s)};
    for (const std::string& f : Flags(profile)) args.push_back(f);
    return args;
  }

  // rqf-ctl `command` to the run in dir_/run, with the identity of `profile`.
  std::vector<std::string> Ctl(const std::string& profile, const std::string& command) const {
    return {RQF_CTL_BINARY,     "--run-dir",    (dir_ / "run").string(),
            "--dds-profile",    profile,        "--dds-profiles-dir",
            std::string(RQF_SOURCE_DIR) + "/deploy/profiles", "--timeout-s", "15", command};
  }

  void RunEnrolledActorsAndIntruders(const std::string& transport, const std::string& label);

  std::filesystem::path dir_;
  int domain_ = 0;
  std::string prefix_;
};

// The enrolled learner and actors with the profiles make-pki.sh writes for `transport` (udp or tcp), and the
// three intruders over the same transport. `label` names the [ MEASURED ] lines.
void SecurityTest::RunEnrolledActorsAndIntruders(const std::string& transport, const std::string& label) {
  // Commands before the actors start (the learner waits for them): the operator's status is answered; a pause
  // sent with an actor's identity is not (Fast DDS refuses that identity a writer on rqf/command, or the
  // learner never matches it), so the run below could not finish if it had been applied.
  //
  // The start gets a second try -- new identities, a new learner on another domain, topic prefix and TCP port
  // -- when the operator's participant and the learner's never match (no reply within rqf-ctl's timeout): on
  // CI (2026-12-25) the first secure participants of both transports once never completed Fast DDS 2.9's
  // handshake ("No key material yet" at the learner for minutes). Over TCP most such stalls here were two
  // processes with the same participant id (the TCP transport binds no port, so every process took id 0; ids
  // are now reserved on the host); rqf-ctl also starts over with a new participant every --rejoin-after-s (5 s).
  // The second try stays for a stall neither cures. It must go through, everything after it is checked as
  // before, and the [ RETRY ] line says it happened. (A new TCP port for it: the killed learner's may still
  // be held.)
  std::unique_ptr<ChildProcess> learner;
  Clock::time_point start;
  std::string pki, rogue, plain_profile;
  for (int attempt = 1;; ++attempt) {
    std::vector<std::string> transport_flags = {"--transport", transport};
    if (transport == "tcp") {
      // This test's own port, so that another run on the machine does not hold it.
      transport_flags.push_back("--tcp-port");
      transport_flags.push_back(std::to_string(20000 + int((getpid() + 7919 * (attempt - 1)) % 20000)));
    }
    std::string log;
    std::vector<std::string> pki_flags = transport_flags;
    pki_flags.insert(pki_flags.end(), {"--deny-role", "intruder"});
    const std::string suffix = "-" + std::to_string(attempt);
    ASSERT_TRUE(MakePki("pki" + suffix, pki_flags, &log)) << log;
    ASSERT_TRUE(MakePki("rogue" + suffix, transport_flags, &log)) << log;
    pki = (dir_ / ("pki" + suffix)).string();
    rogue = (dir_ / ("rogue" + suffix)).string();

    // The actor's profile with its security properties taken out: same transport, discovery and peers.
    std::ifstream secure_in(pki + "/actor.xml");
    std::string plain((std::istreambuf_iterator<char>(secure_in)), std::istreambuf_iterator<char>());
    const size_t policy = plain.find("<propertiesPolicy>");
    const std::string policy_end = "</propertiesPolicy>";
    ASSERT_NE(policy, std::string::npos) << "actor.xml has no propertiesPolicy";
    plain.erase(policy, plain.find(policy_end) + policy_end.size() - policy);
    const std::string name = "profile_name=\"rqf.actor\"";
    ASSERT_NE(plain.find(name), std::string::npos);
    plain.replace(plain.find(name), name.size(), "profile_name=\"rqf.plain\"");
    plain_profile = pki + "/plain.xml";  // the profile name is the file's stem
    std::ofstream(plain_profile) << plain;

    std::filesystem::remove_all(dir_ / "run");
    std::vector<std::string> learner_args = {RQF_LEARNER_BINARY, "--run-dir", (dir_ / "run").string()};
    for (const std::string& f : Flags(pki + "/learner.xml")) learner_args.push_back(f);
    learner = std::make_unique<ChildProcess>(learner_args);
    ASSERT_TRUE(learner->running());
    start = Clock::now();
    ASSERT_NE(learner->WaitForLine("{\"event\":\"ready\"", seconds(60)), "")
        << "the learner did not start with its secure profile:\n"
        << learner->output();
    ChildProcess status(Ctl(pki + "/operator.xml", "status"));
    const std::string reply = status.WaitForLine("{\"event\":\"reply\"", seconds(60));
    const int status_code = status.Wait(seconds(30));
    if (reply.empty() && attempt == 1) {
      std::printf(
          "[ RETRY    ] %s: the operator's status got no reply (rqf-ctl exit %d); new identities and a "
          "new learner on another domain, prefix and port\n%s\n",
          label.c_str(), status_code, status.output().c_str());
      learner.reset();
      domain_ = 20 + (domain_ - 20 + 101) % 200;
      prefix_ = prefix_.substr(0, prefix_.size() - 1) + "_retry/";
      continue;
    }
    EXPECT_NE(reply.find("\"result\":\"applied\""), std::string::npos) << status.output();
    EXPECT_EQ(status_code, 0) << status.output();
    break;
  }
  {
    ChildProcess pause(Ctl(pki + "/actor.xml", "pause"));
    EXPECT_EQ(pause.WaitForLine("{\"event\":\"reply\"", seconds(60)), "") << pause.output();
    EXPECT_EQ(pause.Wait(seconds(30)), 1) << pause.output();
  }

  // The intruders first, so that they are there the whole run.
  ChildProcess no_certificate(Actor(plain_profile, "train", 0, 20));
  ChildProcess no_permissions(Actor(pki + "/intruder.xml", "train", 1, 20));
  ChildProcess other_ca(Actor(rogue + "/actor.xml", "train", 0, 20));
  ChildProcess eval(Actor(pki + "/actor.xml", "eval", 0, 60));
  ChildProcess train0(Actor(pki + "/actor.xml", "train", 0, 60));
  ChildProcess train1(Actor(pki + "/actor.xml", "train", 1, 60));
  for (ChildProcess* p : {&no_certificate, &no_permissions, &other_ca, &eval, &train0, &train1}) {
    ASSERT_TRUE(p->running());
  }

  const std::string learner_final = learner->WaitForLine("{\"event\":\"final\"", seconds(240));
  const double run_s = std::chrono::duration<double>(Clock::now() - start).count();
  ASSERT_NE(learner_final, "") << "the secure smoke run did not finish in 240 s";
  EXPECT_EQ(learner->Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] %s learner: %s\n", label.c_str(), learner_final.c_str());

  long long steps_sent = 0;
  std::vector<std::string> finals;
  for (ChildProcess* actor : {&train0, &train1, &eval}) {
    const std::string line = actor->WaitForLine("{\"event\":\"final\"", seconds(60));
    EXPECT_EQ(actor->Wait(seconds(30)), 0) << actor->output();
    ASSERT_NE(line, "") << "an enrolled actor printed no final line:\n" << actor->output();
    EXPECT_EQ(JsonBool(line, "stopped_by_request"), false) << line;
    EXPECT_GT(JsonInt(line, "weights_applied").value_or(0), 0) << line;
    std::printf("[ MEASURED ] %s actor: %s\n", label.c_str(), line.c_str());
    steps_sent += JsonInt(line, "steps_sent").value_or(0);
    finals.push_back(line);
  }
  EXPECT_EQ(JsonBool(learner_final, "done"), true);
  EXPECT_EQ(JsonInt(learner_final, "rejected_total"), 0) << learner_final;
  {
    std::ifstream events(dir_ / "run" / "events.csv");
    std::vector<std::string> rows;
    for (std::string line; std::getline(events, line);) rows.push_back(line);
    ASSERT_EQ(rows.size(), 2u) << "a header and the operator's status, nothing from the actor's identity";
    EXPECT_NE(rows[1].find(",status,status,applied,"), std::string::npos) << rows[1];
  }
  // Every env step the learner accepted came from an enrolled actor, and all of theirs arrived.
  EXPECT_EQ(JsonInt(learner_final, "env_steps"), steps_sent);
  EXPECT_GT(steps_sent, 0);

  struct Intruder {
    ChildProcess* process;
    const char* what;
  };
  for (const Intruder& intruder : {Intruder{&no_certificate, "the actor without a certificate"},
                                   Intruder{&no_permissions, "the actor whose permissions allow nothing"},
                                   Intruder{&other_ca, "the actor of another CA"}}) {
    const std::string final_line = intruder.process->WaitForLine("{\"event\":\"final\"", seconds(40));
    // Not a success: 1 (no learner heard, or its participant refused).
    const int code = intruder.process->Wait(seconds(40));
    EXPECT_EQ(code, 1) << intruder.what << ":\n" << intruder.process->output();
    std::printf("[ INFO     ] %s exited with %d\n", intruder.what, code);
    EXPECT_EQ(intruder.process->output().find("{\"event\":\"joined\""), std::string::npos)
        << intruder.what << " joined the run:\n"
        << intruder.process->output();
    if (!final_line.empty()) {
      EXPECT_EQ(JsonInt(final_line, "weights_applied"), 0) << intruder.what << ": " << final_line;
      EXPECT_EQ(JsonInt(final_line, "steps_sent"), 0) << intruder.what << ": " << final_line;
    }
  }
  std::printf(
      "[ MEASURED ] %s smoke run: %.1f s from learner start to final line, %lld env steps (%.0f "
      "transitions/s); weights latency at train actor 0 p50 %.2f ms, p99 %.2f ms\n",
      label.c_str(), run_s, steps_sent, double(steps_sent) / run_s,
      JsonNumber(finals[0], "weights_latency_ms_p50").value_or(-1),
      JsonNumber(finals[0], "weights_latency_ms_p99").value_or(-1));
}

TEST_F(SecurityTest, EnrolledActorsTrainAndActorsWithoutCertificateOrPermissionsGetNothingIn) {
  RunEnrolledActorsAndIntruders("udp", "secure_udp");
}

// The same over Fast DDS's TCPv4 transport (make-pki.sh's default, the profile for a lossy network): the
// learner listens, the others connect, and the intruders over TCP get nothing either.
TEST_F(SecurityTest, OverTcpEnrolledActorsTrainAndActorsWithoutCertificateOrPermissionsGetNothingIn) {
  RunEnrolledActorsAndIntruders("tcp", "secure_tcp");
}

// An actor whose permissions admit it to no domain is refused its participant by Fast DDS's access control
// ("Not found a rule allowing to use the domain_id") and must say so and exit 1, not crash. (It used to die
// of SIGSEGV: Fast DDS's log thread handed an entry to spdlog after main() had shut spdlog down; the
// processes now stop Fast DDS's logging first, transport::StopDdsLogging.)
TEST_F(SecurityTest, AnActorWhosePermissionsAllowNothingExitsWithCodeOne) {
  std::string log;
  ASSERT_TRUE(MakePki("pki", {"--deny-role", "intruder"}, &log)) << log;
  for (int attempt = 0; attempt < 3; ++attempt) {
    ChildProcess intruder(Actor((dir_ / "pki" / "intruder.xml").string(), "train", 0, 10));
    ASSERT_TRUE(intruder.running());
    EXPECT_EQ(intruder.WaitForLine("{\"event\":\"joined\"", seconds(30)), "");
    EXPECT_EQ(intruder.Wait(seconds(30)), 1) << "attempt " << attempt << ": not exit code 1 (-1: a signal)";
  }
}

// The profile `from` with every `what` replaced by `with`, written to dir_/name.
std::string EditedProfile(const std::filesystem::path& dir, const std::string& from, const std::string& what,
                          const std::string& with, const std::string& name) {
  std::ifstream in(from);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + with.size())) {
    text.replace(at, what.size(), with);
  }
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

TEST_F(SecurityTest, ProfilesOfMakePkiAndThePlainProfilesPassThePreflightCheck) {
  std::string log;
  ASSERT_TRUE(MakePki("pki-udp", {"--transport", "udp"}, &log)) << log;
  ASSERT_TRUE(MakePki("pki-tcp", {}, &log)) << log;
  for (const char* pki : {"pki-udp", "pki-tcp"}) {
    for (const char* role : {"learner", "actor", "recorder"}) {
      const transport::TransportStatus status =
          transport::CheckSecurityProfile((dir_ / pki / (std::string(role) + ".xml")).string());
      EXPECT_TRUE(status.ok()) << pki << "/" << role << ": " << status.ToString();
    }
  }
  const transport::TransportStatus plain =
      transport::CheckSecurityProfile(std::string(RQF_SOURCE_DIR) + "/deploy/profiles/multihost.xml");
  EXPECT_TRUE(plain.ok()) << plain.ToString();
}

TEST_F(SecurityTest, PreflightCheckNamesTheFileAndFieldOfEachMistake) {
  std::string log;
  ASSERT_TRUE(MakePki("pki", {}, &log)) << log;
  ASSERT_TRUE(MakePki("rogue", {}, &log)) << log;
  const std::string pki = (dir_ / "pki").string();
  const std::string actor = pki + "/actor.xml";
  struct Case {
    std::string what, with, expect_property, expect_text;
  };
  const std::vector<Case> cases = {
      {"file://" + pki +
           "/ca.pem</value></property>\n            <property><name>dds.sec.auth.builtin.PKI-DH."
           "identity_certificate",
       "file:///nonexistent/ca.pem</value></property>\n            "
       "<property><name>dds.sec.auth.builtin.PKI-DH."
       "identity_certificate",
       "PKI-DH.identity_ca", "/nonexistent/ca.pem does not exist"},
      {"file://" + pki + "/actor.key", "file://" + pki + "/learner.key", "PKI-DH.private_key",
       "is not the key of"},
      {"file://" + pki + "/actor.key", pki + "/actor.key", "PKI-DH.private_key", "not a file:/// URI"},
      {"file://" + pki + "/governance.p7s", "file://" + pki + "/governance.xml",
       "Access-Permissions.governance", "bare XML"},
      {"file://" + pki + "/governance.p7s", "file://" + (dir_ / "rogue").string() + "/governance.p7s",
       "Access-Permissions.governance", "is not signed by"},
      {"file://" + pki + "/permissions-actor.p7s", "file://" + pki + "/permissions-learner.p7s",
       "Access-Permissions.permissions", "has the <subject_name> 'CN=rqf-actor,O=rqf,C=XX'"},
  };
  int index = 0;
  for (const Case& c : cases) {
    const std::string profile =
        EditedProfile(dir_, actor, c.what, c.with, "case" + std::to_string(index++) + ".xml");
    const transport::TransportStatus status = transport::CheckSecurityProfile(profile);
    EXPECT_FALSE(status.ok()) << "case " << index << " passed";
    EXPECT_NE(status.message().find(c.expect_property), std::string::npos) << status.message();
    EXPECT_NE(status.message().find(c.expect_text), std::string::npos) << status.message();
    EXPECT_NE(status.message().find(profile), std::string::npos) << status.message();
    std::printf("[ INFO     ] %s\n", status.message().c_str());
  }
}

// The script refuses what it cannot make, with the reason.
TEST_F(SecurityTest, MakePkiRejectsALearnerHostThatIsNotAnIpv4Address) {
  std::string log;
  EXPECT_FALSE(MakePki("bad", {"--learner-host", "learner.example"}, &log));
  EXPECT_NE(log.find("--learner-host must be an IPv4 address"), std::string::npos) << log;
}

}  // namespace
}  // namespace rqf
