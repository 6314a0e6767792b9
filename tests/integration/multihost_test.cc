// The smoke run across "hosts": three Linux network namespaces on this machine, joined by veth pairs to a
// bridge in the learner's namespace. The learner and the Fast DDS discovery server (started by
// deploy/run-discovery-server.sh) run in namespace L; train actor 0 and the eval actor in namespace A,
// train actor 1 in namespace B. Every process uses the "multihost" profile (UDPv4 only, a client of the
// discovery server), so nothing goes through shared memory: each sample crosses a veth link.
//
//        L: 10.77.0.1 on bridge br0  (learner, discovery server)
//         |-- veth pa ---- eth0  A: 10.77.0.2  (train actor 0, eval actor 0)
//         `-- veth pb ---- eth0  B: 10.77.0.3  (train actor 1)
//
// A second test adds 10 % packet loss on both directions of both actor links (tc netem, or nftables
// random drops where the kernel has no netem); a third runs the same lossy links under DDS-Security over TCP
// (deploy/security/make-pki.sh --transport tcp: the learner listens, the actors connect, no discovery server).
//
// Needs root (network namespaces); skips otherwise. The namespaces are named after this process's id and
// deleted on every exit path of a test (and, if a killed earlier run left some, at the next start).
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/integration/child_process.h"
#include "tests/integration/json_fields.h"

#ifndef RQF_LEARNER_BINARY
#error "RQF_LEARNER_BINARY must name the rqf-learner executable"
#endif
#ifndef RQF_ACTOR_BINARY
#error "RQF_ACTOR_BINARY must name the rqf-actor executable"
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

constexpr char kNamespacePrefix[] = "rqfmh";
constexpr char kLearnerIp[] = "10.77.0.1";
constexpr int kDiscoveryPort = 11811;

// The float32 payload of one Params sample, from the line of the learner's log (run_dir/learner.log)
// "RQF with 4 agents, 7302 parameters each": agents x parameters x 4 bytes; 0 when the line is not there.
long long ParamsPayloadBytes(const std::filesystem::path& learner_log) {
  std::ifstream in(learner_log);
  const std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::regex line(R"((\d+) agents, (\d+) parameters each)");
  std::smatch match;
  if (!std::regex_search(log, match, line)) return 0;
  return std::stoll(match[1].str()) * std::stoll(match[2].str()) * static_cast<long long>(sizeof(float));
}

std::string IpBinary() {
  for (const char* path : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"}) {
    if (access(path, X_OK) == 0) return path;
  }
  return "";
}

// Runs a shell command; true iff it exited 0. Its output goes to `log` when given, else is discarded.
bool Shell(const std::string& command, std::string* log = nullptr) {
  const std::string full = "(" + command + ") 2>&1";
  FILE* pipe = popen(full.c_str(), "r");
  if (pipe == nullptr) return false;
  char buffer[512];
  std::string out;
  while (std::fgets(buffer, sizeof(buffer), pipe) != nullptr) out += buffer;
  const int status = pclose(pipe);
  if (log != nullptr) *log += "$ " + command + "\n" + out;
  return status == 0;
}

// Deletes the namespaces of earlier runs of this test whose process is gone (a SIGKILLed run cannot
// clean up after itself).
void DeleteStaleNamespaces() {
  std::string list;
  Shell(IpBinary() + " netns list", &list);
  std::istringstream lines(list);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind(kNamespacePrefix, 0) != 0) continue;
    const std::string name = line.substr(0, line.find(' '));
    const long pid = std::strtol(name.c_str() + sizeof(kNamespacePrefix) - 1, nullptr, 10);
    if (pid > 0 && kill(pid_t(pid), 0) != 0) Shell(IpBinary() + " netns delete " + name);
  }
}

// The three namespaces and their links; Create() builds them, the destructor deletes them.
class Topology {
 public:
  ~Topology() {
    for (const std::string& ns : created_) Shell(ip_ + " netns delete " + ns);
  }

  // Builds L, A, B as in the file comment. False (with the commands and their output in *log) when any
  // step fails; what was created is still deleted by the destructor.
  bool Create(std::string* log) {
    ip_ = IpBinary();
    const std::string stem = kNamespacePrefix + std::to_string(getpid()) + "_" + std::to_string(count_++);
    learner_ = stem + "L";
    actor_a_ = stem + "A";
    actor_b_ = stem + "B";
    for (const std::string& ns : {learner_, actor_a_, actor_b_}) {
      if (!Shell(ip_ + " netns add " + ns, log)) return false;
      created_.push_back(ns);
      if (!Shell(ip_ + " -n " + ns + " link set lo up", log)) return false;
    }
    const std::string l = ip_ + " -n " + learner_;
    if (!Shell(l + " link add br0 type bridge", log) ||
        !Shell(l + " addr add " + kLearnerIp + "/24 dev br0", log) || !Shell(l + " link set br0 up", log)) {
      return false;
    }
    return Attach(actor_a_, "pa", "10.77.0.2", log) && Attach(actor_b_, "pb", "10.77.0.3", log);
  }

  // `percent` % loss in each direction of each actor link. With tc netem (sch_netem) where the kernel
  // has it: on the egress of the actor's eth0 and of its bridge port. Otherwise with nftables (random
  // drops of the frames on the actor's eth0, both ways), which kernels without netem often still have.
  // *how says which was used.
  bool AddLoss(int percent, std::string* log, std::string* how) {
    const std::string loss = std::to_string(percent) + "%";
    if (Netem(actor_a_, "eth0", loss, log)) {
      *how = "tc netem";
      return Netem(learner_, "pa", loss, log) && Netem(actor_b_, "eth0", loss, log) &&
             Netem(learner_, "pb", loss, log);
    }
    *how = "nftables numgen";
    return Nft(actor_a_, percent, log) && Nft(actor_b_, percent, log);
  }

  // argv that runs `argv` inside namespace `ns` (ip netns exec execs it: the child's pid is the program's).
  std::vector<std::string> In(const std::string& ns, std::vector<std::string> argv) const {
    argv.insert(argv.begin(), {ip_, "netns", "exec", ns});
    return argv;
  }

  // Bytes received on an actor namespace's eth0 (-1 if unreadable).
  long long ReceivedBytes(const std::string& ns) const {
    std::string out;
    if (!Shell(ip_ + " netns exec " + ns + " cat /sys/class/net/eth0/statistics/rx_bytes", &out)) return -1;
    const size_t newline = out.find('\n');
    return std::strtoll(out.c_str() + newline + 1, nullptr, 10);
  }

  const std::string& learner() const { return learner_; }
  const std::string& actor_a() const { return actor_a_; }
  const std::string& actor_b() const { return actor_b_; }

 private:
  bool Attach(const std::string& ns, const std::string& port, const std::string& ip, std::string* log) {
    const std::string l = ip_ + " -n " + learner_;
    return Shell(l + " link add " + port + " type veth peer name eth0 netns " + ns, log) &&
           Shell(l + " link set " + port + " master br0 up", log) &&
           Shell(ip_ + " -n " + ns + " addr add " + ip + "/24 dev eth0", log) &&
           Shell(ip_ + " -n " + ns + " link set eth0 up", log);
  }
  bool Netem(const std::string& ns, const std::string& dev, const std::string& loss, std::string* log) {
    return Shell(ip_ + " netns exec " + ns + " tc qdisc add dev " + dev + " root netem loss " + loss, log);
  }
  // Drops `percent` % of the frames eth0 receives and sends (netdev ingress and egress hooks: after IP
  // fragmentation, so a lost frame loses its datagram as on a real link, the same as netem).
  bool Nft(const std::string& ns, int percent, std::string* log) {
    const std::string drop = "numgen random mod 100 < " + std::to_string(percent) + " counter drop";
    const std::string chain = "'add chain netdev rqf_loss ";
    const std::string nft = ip_ + " netns exec " + ns + " nft ";
    return Shell(nft + "add table netdev rqf_loss", log) &&
           Shell(nft + chain + "in { type filter hook ingress device eth0 priority 0; policy accept; }'",
                 log) &&
           Shell(nft + chain + "out { type filter hook egress device eth0 priority 0; policy accept; }'",
                 log) &&
           Shell(nft + "'add rule netdev rqf_loss in " + drop + "'", log) &&
           Shell(nft + "'add rule netdev rqf_loss out " + drop + "'", log);
  }

  static inline int count_ = 0;
  std::string ip_;
  std::string learner_, actor_a_, actor_b_;
  std::vector<std::string> created_;
};

// True iff process `pid` maps no Fast DDS shared-memory segment (/dev/shm/fastrtps_*).
bool MapsNoSharedMemorySegment(pid_t pid, std::string* found) {
  std::ifstream maps("/proc/" + std::to_string(pid) + "/maps");
  std::string line;
  bool none = true;
  while (std::getline(maps, line)) {
    if (line.find("/dev/shm/fastrtps") != std::string::npos) {
      none = false;
      *found += line + "\n";
    }
  }
  return none;
}

class MultiHostTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (geteuid() != 0) GTEST_SKIP() << "needs root to create network namespaces (ip netns); run as root";
    if (IpBinary().empty()) GTEST_SKIP() << "iproute2's ip is not installed (deploy/setup.sh installs it)";
    DeleteStaleNamespaces();
    std::string log;
    if (!topology_.Create(&log)) GTEST_SKIP() << "cannot build the network namespaces:\n" << log;
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    run_dir_ =
        std::filesystem::temp_directory_path() / ("rqf_multihost_" + std::to_string(getpid()) + "_" + name);
    std::filesystem::remove_all(run_dir_);
    std::filesystem::create_directories(run_dir_);
  }
  void TearDown() override {
    if (!HasFailure() && !run_dir_.empty()) std::filesystem::remove_all(run_dir_);
  }

  // The flags of `role` ("learner" or "actor"): the multihost profile with the discovery server, or with
  // UseSecureTcp() that role's profile of make-pki.sh --transport tcp.
  std::vector<std::string> DdsFlags(const std::string& role) const {
    std::vector<std::string> flags = {"--config", std::string(RQF_SOURCE_DIR) + "/configs/smoke.textproto",
                                      "--dds-prefix", "rqf_multihost/"};
    if (secure_pki_.empty()) {
      flags.insert(flags.end(), {"--dds-profile", "multihost", "--dds-profiles-dir",
                                 std::string(RQF_SOURCE_DIR) + "/deploy/profiles", "--discovery-server",
                                 std::string(kLearnerIp) + ":" + std::to_string(kDiscoveryPort)});
    } else {
      flags.insert(flags.end(), {"--dds-profile", (secure_pki_ / (role + ".xml")).string()});
    }
    return flags;
  }
  // DDS-Security over TCP: make-pki.sh's CA, identities and profiles with the learner's address of namespace L
  // (the learner listens there, the actors connect; no discovery server). False with the script's output.
  bool UseSecureTcp(std::string* log) {
    const std::filesystem::path pki = run_dir_ / "pki";
    const std::string command = std::string(RQF_SOURCE_DIR) + "/deploy/security/make-pki.sh " + pki.string() +
                                " --learner-host " + kLearnerIp + " --transport tcp";
    if (!Shell(command, log)) return false;
    secure_pki_ = pki;
    return true;
  }
  std::vector<std::string> ActorArgs(const std::string& role, int index) const {
    std::vector<std::string> args = {RQF_ACTOR_BINARY,       "--role", role, "--index", std::to_string(index),
                                     "--wait-for-learner-s", "60"};
    for (const std::string& flag : DdsFlags("actor")) args.push_back(flag);
    return args;
  }

  // Runs the smoke config across the namespaces and checks it completes with every transition that an
  // actor counts as sent inserted by the learner, none rejected. `timeout` bounds the whole run.
  void RunSmokeAcrossNamespaces(seconds timeout, const std::string& label) {
    std::optional<ChildProcess> discovery;  // the secure profiles find the learner by unicast instead
    if (secure_pki_.empty()) {
      discovery.emplace(topology_.In(
          topology_.learner(), {std::string(RQF_SOURCE_DIR) + "/deploy/run-discovery-server.sh", "--listen",
                                kLearnerIp, "--port", std::to_string(kDiscoveryPort)}));
      ASSERT_TRUE(discovery->running());
      ASSERT_NE(discovery->WaitForLine("### Server is running ###", seconds(20)), "")
          << "the discovery server did not start:\n"
          << discovery->output();
    }

    // Both train actors must join before training starts: the smoke run lasts seconds, and an actor whose
    // discovery lost packets could otherwise find the run over.
    std::vector<std::string> learner_args = {RQF_LEARNER_BINARY, "--run-dir", (run_dir_ / "run").string(),
                                             "--wait-for-train-actors", "2"};
    for (const std::string& flag : DdsFlags("learner")) learner_args.push_back(flag);
    ChildProcess learner(topology_.In(topology_.learner(), learner_args));
    ASSERT_TRUE(learner.running());
    const Clock::time_point start = Clock::now();
    ASSERT_NE(learner.WaitForLine("{\"event\":\"ready\"", seconds(60)), "") << learner.output();

    ChildProcess eval(topology_.In(topology_.actor_a(), ActorArgs("eval", 0)));
    ChildProcess train0(topology_.In(topology_.actor_a(), ActorArgs("train", 0)));
    ChildProcess train1(topology_.In(topology_.actor_b(), ActorArgs("train", 1)));
    ASSERT_TRUE(eval.running() && train0.running() && train1.running());
    for (ChildProcess* actor : {&train0, &train1, &eval}) {
      ASSERT_NE(actor->WaitForLine("{\"event\":\"joined\"", seconds(60)), "")
          << "an actor never joined the learner across the namespaces:\n"
          << actor->output();
    }
    std::string mapped;
    EXPECT_TRUE(MapsNoSharedMemorySegment(learner.pid(), &mapped))
        << "the learner maps Fast DDS shared memory:\n"
        << mapped;
    EXPECT_TRUE(MapsNoSharedMemorySegment(train1.pid(), &mapped)) << "an actor maps Fast DDS shared memory:\n"
                                                                  << mapped;

    const std::string learner_final = learner.WaitForLine("{\"event\":\"final\"", timeout);
    const double run_s = std::chrono::duration<double>(Clock::now() - start).count();
    ASSERT_NE(learner_final, "") << "the learner did not finish within " << timeout.count() << " s";
    EXPECT_EQ(learner.Wait(seconds(30)), 0);
    std::vector<std::string> finals;
    for (ChildProcess* actor : {&train0, &train1, &eval}) {
      finals.push_back(actor->WaitForLine("{\"event\":\"final\"", seconds(60)));
      EXPECT_EQ(actor->Wait(seconds(30)), 0) << actor->output();
    }
    std::printf("[ MEASURED ] %s learner: %s\n", label.c_str(), learner_final.c_str());
    for (const std::string& line : finals)
      std::printf("[ MEASURED ] %s actor: %s\n", label.c_str(), line.c_str());

    EXPECT_EQ(JsonBool(learner_final, "done"), true);
    EXPECT_EQ(JsonInt(learner_final, "rejected_total"), 0) << learner_final;
    long long steps_sent = 0;
    for (size_t k = 0; k < 2; ++k) {
      ASSERT_NE(finals[k], "") << "train actor " << k << " printed no final line";
      EXPECT_EQ(JsonBool(finals[k], "stopped_by_request"), false)
          << "train actor " << k << " did not end by the learner's stop";
      EXPECT_EQ(JsonInt(finals[k], "learners_seen"), 1);
      EXPECT_GT(JsonInt(finals[k], "weights_applied").value_or(0), 0)
          << "no weights reached train actor " << k;
      steps_sent += JsonInt(finals[k], "steps_sent").value_or(0);
    }
    ASSERT_NE(finals[2], "") << "the eval actor printed no final line";
    EXPECT_GT(JsonInt(finals[2], "eval_rounds_run").value_or(0), 0);
    // Lossless: each env step an actor counts as sent (written on the reliable KEEP_ALL stream) is in the
    // learner's count, the lossy links included.
    EXPECT_EQ(JsonInt(learner_final, "env_steps"), steps_sent);
    EXPECT_GT(steps_sent, 0);

    // The weights went over the links: every Params sample an actor applied arrived whole through its
    // namespace's interface (no shared memory, checked above), so each host received at least one Params
    // payload per applied version. How many versions an actor gets depends on how fast the machine ends
    // the 80 episodes, so the bound counts what the actors applied rather than a fixed number of bytes.
    const std::filesystem::path learner_log = run_dir_ / "run" / "learner.log";
    const long long params_bytes = ParamsPayloadBytes(learner_log);
    ASSERT_GT(params_bytes, 0) << learner_log << " does not give the agents' parameter count";
    const long long rx_a = topology_.ReceivedBytes(topology_.actor_a());
    const long long rx_b = topology_.ReceivedBytes(topology_.actor_b());
    const long long applied_a = JsonInt(finals[0], "weights_applied").value_or(0) +
                                JsonInt(finals[2], "weights_applied").value_or(0);
    const long long applied_b = JsonInt(finals[1], "weights_applied").value_or(0);
    EXPECT_GE(rx_a, applied_a * params_bytes)
        << "namespace A received " << rx_a << " bytes for " << applied_a << " applied weights versions";
    EXPECT_GE(rx_b, applied_b * params_bytes)
        << "namespace B received " << rx_b << " bytes for " << applied_b << " applied weights versions";

    std::printf(
        "[ MEASURED ] %s: %.1f s from learner start to final line, %lld env steps (%.0f transitions/s); "
        "bytes "
        "received by A %lld, by B %lld; weights latency at train actor 1 p50 %.2f ms, p99 %.2f ms\n",
        label.c_str(), run_s, steps_sent, double(steps_sent) / run_s, rx_a, rx_b,
        JsonNumber(finals[1], "weights_latency_ms_p50").value_or(-1),
        JsonNumber(finals[1], "weights_latency_ms_p99").value_or(-1));
    ::testing::Test::RecordProperty(label + "_run_s", std::to_string(run_s));
    ::testing::Test::RecordProperty(label + "_env_steps", std::to_string(steps_sent));
  }

  Topology topology_;
  std::filesystem::path run_dir_;
  std::filesystem::path secure_pki_;  // set by UseSecureTcp()
};

TEST_F(MultiHostTest, SmokeRunCompletesAcrossNamespacesOverUdpWithCountersThatAgree) {
  RunSmokeAcrossNamespaces(seconds(240), "multihost");
}

TEST_F(MultiHostTest, SmokeRunCompletesWithTenPercentLossOnTheActorLinksAndLosesNoTransition) {
  std::string log, how;
  if (!topology_.AddLoss(10, &log, &how)) {
    // A kernel without both sch_netem and nf_tables' netdev hooks: the loss cannot be made here.
    GTEST_SKIP() << "neither tc netem nor nftables could add packet loss (deploy/setup.sh installs nftables; "
                    "the kernel needs sch_netem or nf_tables):\n"
                 << log;
  }
  std::printf("[ INFO     ] 10 %% loss on the actor links with %s\n", how.c_str());
  RunSmokeAcrossNamespaces(seconds(400), "multihost_loss10");
  // The loss was real: the drop rules or the netem qdiscs counted packets.
  std::string counters;
  Shell(IpBinary() + " netns exec " + topology_.actor_a() +
            " sh -c 'nft list table netdev rqf_loss 2>/dev/null; tc -s qdisc show dev eth0'",
        &counters);
  std::printf("[ MEASURED ] loss counters in namespace A:\n%s\n", counters.c_str());
  if (how == "nftables numgen") {
    long long dropped = 0;
    const std::string key = "counter packets ";
    for (size_t at = counters.find(key); at != std::string::npos; at = counters.find(key, at + 1)) {
      dropped += std::strtoll(counters.c_str() + at + key.size(), nullptr, 10);
    }
    EXPECT_GT(dropped, 100) << "the drop rules dropped almost nothing:\n" << counters;
  }
}

// The profile for a lossy network between hosts: DDS-Security over TCP, 10 % loss each way on the actor links.
// TCP resends a lost segment where UDP loses a whole 16 KiB secure datagram; the run completes with every
// transition an actor sent inserted (docs/BENCHMARKS.md, "The secure transport under loss").
TEST_F(MultiHostTest, SecureSmokeRunOverTcpCompletesWithTenPercentLossAndLosesNoTransition) {
  std::string log, how;
  ASSERT_TRUE(UseSecureTcp(&log)) << log;
  if (!topology_.AddLoss(10, &log, &how)) {
    GTEST_SKIP() << "neither tc netem nor nftables could add packet loss (deploy/setup.sh installs nftables; "
                    "the kernel needs sch_netem or nf_tables):\n"
                 << log;
  }
  std::printf("[ INFO     ] DDS-Security over TCP, 10 %% loss on the actor links with %s\n", how.c_str());
  RunSmokeAcrossNamespaces(seconds(400), "multihost_secure_tcp_loss10");
}

}  // namespace
}  // namespace rqf
