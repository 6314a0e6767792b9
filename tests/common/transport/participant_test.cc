#include "common/transport/participant.h"

#include <cstdio>
#include <cstdlib>
#include <memory>

#include <gtest/gtest.h>
#include <CLI/CLI.hpp>

#include "common/transport/dds_core.h"
#include "common/transport/participant_flags.h"
#include "common/transport/reader.h"
#include "common/transport/writer.h"
#include "tests/common/transport/transport_test_support.h"

namespace rqf::transport {
namespace {

using testing::TestParticipantOptions;

TEST(ParticipantTest, CreatesWithLocalProfileAndPrefixesTopicNames) {
  ParticipantOptions options = TestParticipantOptions("names");
  std::unique_ptr<Participant> participant;
  ASSERT_TRUE(Participant::Create(options, &participant).ok());
  EXPECT_EQ(participant->profile(), "local");
  EXPECT_EQ(participant->domain_id(), options.domain_id);
  EXPECT_EQ(participant->TopicName("params"), options.topic_prefix + "params");

  std::unique_ptr<Writer<Params>> writer;
  ASSERT_TRUE(Writer<Params>::Create(*participant, &writer).ok());
  EXPECT_EQ(writer->topic_name(), options.topic_prefix + "params");
}

TEST(ParticipantTest, RejectsDomainIdOutOfRange) {
  ParticipantOptions options = TestParticipantOptions("domain");
  options.domain_id = 233;
  std::unique_ptr<Participant> participant;
  TransportStatus status = Participant::Create(options, &participant);
  EXPECT_EQ(status.code(), TransportCode::kInvalidArgument);
  EXPECT_NE(status.message().find("233"), std::string::npos) << status.ToString();
  EXPECT_EQ(participant, nullptr);
}

TEST(ParticipantTest, RejectsTopicPrefixWithASpace) {
  ParticipantOptions options = TestParticipantOptions("prefix");
  options.topic_prefix = "my run/";
  std::unique_ptr<Participant> participant;
  TransportStatus status = Participant::Create(options, &participant);
  EXPECT_EQ(status.code(), TransportCode::kInvalidArgument);
  EXPECT_NE(status.message().find("my run/"), std::string::npos) << status.ToString();
}

TEST(ParticipantTest, MissingProfileNamesTheFileItLookedFor) {
  ParticipantOptions options = TestParticipantOptions("missing");
  options.profile = "no_such_profile";
  std::unique_ptr<Participant> participant;
  TransportStatus status = Participant::Create(options, &participant);
  EXPECT_EQ(status.code(), TransportCode::kNotFound);
  EXPECT_NE(status.message().find("no_such_profile.xml"), std::string::npos) << status.ToString();
}

TEST(ParticipantTest, ProfileComesFromTheEnvironmentWhenNotGiven) {
  ParticipantOptions options = TestParticipantOptions("env");
  options.profile.clear();
  ASSERT_EQ(setenv("RQF_DDS_PROFILE", "from_the_environment", /*overwrite=*/1), 0);
  EXPECT_EQ(ResolveParticipantOptions(options).profile, "from_the_environment");
  std::unique_ptr<Participant> participant;
  TransportStatus status = Participant::Create(options, &participant);
  ASSERT_EQ(unsetenv("RQF_DDS_PROFILE"), 0);
  EXPECT_EQ(status.code(), TransportCode::kNotFound);
  EXPECT_NE(status.message().find("from_the_environment.xml"), std::string::npos) << status.ToString();
  EXPECT_EQ(ResolveParticipantOptions(options).profile, "local");
}

TEST(ParticipantTest, TheProfileFlagsHelpNamesTheDefaultThatApplies) {
  // With a config, its transport.profile applies and $RQF_DDS_PROFILE is not read: help must not say otherwise.
  CLI::App with_config("with config");
  ParticipantOptions options = TestParticipantOptions("help");
  AddParticipantFlags(&with_config, &options, DdsFlagDefaults::kConfig);
  const std::string config_help = with_config.help();
  EXPECT_NE(config_help.find("default: the config's transport.profile"), std::string::npos) << config_help;
  EXPECT_EQ(config_help.find("$RQF_DDS_PROFILE, else local"), std::string::npos) << config_help;
  CLI::App with_run_dir("with run dir");
  AddParticipantFlags(&with_run_dir, &options, DdsFlagDefaults::kRunDirEndpoint);
  const std::string run_dir_help = with_run_dir.help();
  EXPECT_NE(run_dir_help.find("the profile of --run-dir's learner, else $RQF_DDS_PROFILE, else local"),
            std::string::npos)
      << run_dir_help;
}

TEST(ParticipantTest, XmlFileWithoutTheExpectedProfileNameIsReported) {
  const std::string path = ::testing::TempDir() + "/rqf_wrong_name_" + std::to_string(getpid()) + ".xml";
  {
    FILE* file = std::fopen(path.c_str(), "w");
    ASSERT_NE(file, nullptr);
    std::fputs(
        "<?xml version=\"1.0\"?><dds "
        "xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\"><profiles>"
        "<participant profile_name=\"some.other.name\"><rtps/></participant></profiles></dds>",
        file);
    std::fclose(file);
  }
  ParticipantOptions options = TestParticipantOptions("xml");
  options.profile = path;
  std::unique_ptr<Participant> participant;
  TransportStatus status = Participant::Create(options, &participant);
  std::remove(path.c_str());
  EXPECT_EQ(status.code(), TransportCode::kNotFound);
  EXPECT_NE(status.message().find("rqf.rqf_wrong_name_"), std::string::npos) << status.ToString();
}

// Fast DDS's TCP transport binds no port per participant, so the free-port check found every id free and
// every TCP participant of a host took id 0: two clients with one id have the same locators (logical ports),
// and one of them heard nothing (a secure TCP actor that never joined). In one process Fast DDS refused the
// second; across processes both ran. Each participant now reserves its id on the host.
TEST(ParticipantTest, TwoTcpClientsOfOneHostGetDifferentParticipantIds) {
  const std::string stem = "rqf_tcp_client_" + std::to_string(getpid());
  const std::string path = ::testing::TempDir() + "/" + stem + ".xml";
  {
    FILE* file = std::fopen(path.c_str(), "w");
    ASSERT_NE(file, nullptr);
    std::fprintf(
        file,
        "<?xml version=\"1.0\"?><dds xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">"
        "<profiles><transport_descriptors><transport_descriptor><transport_id>tcp</transport_id>"
        "<type>TCPv4</type></transport_descriptor></transport_descriptors>"
        "<participant profile_name=\"rqf.%s\"><rtps><useBuiltinTransports>false</useBuiltinTransports>"
        "<userTransports><transport_id>tcp</transport_id></userTransports></rtps></participant>"
        "</profiles></dds>",
        stem.c_str());
    std::fclose(file);
  }
  ParticipantOptions options = TestParticipantOptions("tcp_ids");
  options.profile = path;
  std::unique_ptr<Participant> first, second;
  ASSERT_TRUE(Participant::Create(options, &first).ok());
  ASSERT_TRUE(Participant::Create(options, &second).ok());
  const int32_t first_id = first->core()->participant->get_qos().wire_protocol().participant_id;
  const int32_t second_id = second->core()->participant->get_qos().wire_protocol().participant_id;
  EXPECT_GE(first_id, 0);
  EXPECT_GE(second_id, 0);
  EXPECT_NE(first_id, second_id);
  // A released id is free again: the next participant may take it.
  first.reset();
  std::unique_ptr<Participant> third;
  ASSERT_TRUE(Participant::Create(options, &third).ok());
  std::remove(path.c_str());
  EXPECT_EQ(third->core()->participant->get_qos().wire_protocol().participant_id, first_id);
}

TEST(ParticipantTest, MultihostProfileCreatesADiscoveryServerClient) {
  // No server runs: creating the client must still succeed (it keeps pinging the server).
  ParticipantOptions options = TestParticipantOptions("multihost");
  options.profile = "multihost";
  options.discovery_server = "127.0.0.1:" + std::to_string(20000 + getpid() % 20000);
  std::unique_ptr<Participant> participant;
  TransportStatus status = Participant::Create(options, &participant);
  ASSERT_TRUE(status.ok()) << status.ToString();
  EXPECT_EQ(participant->profile(), "multihost");
}

TEST(ParticipantTest, RejectsDiscoveryServerWithoutAPort) {
  ParticipantOptions options = TestParticipantOptions("server");
  options.discovery_server = "not an address";
  std::unique_ptr<Participant> participant;
  TransportStatus status = Participant::Create(options, &participant);
  EXPECT_EQ(status.code(), TransportCode::kInvalidArgument);
  EXPECT_NE(status.message().find("not an address"), std::string::npos) << status.ToString();
}

TEST(ParticipantTest, EndpointsMayOutliveTheirParticipant) {
  std::unique_ptr<Participant> participant;
  ASSERT_TRUE(Participant::Create(TestParticipantOptions("lifetime"), &participant).ok());
  std::unique_ptr<Writer<ProcessHeartbeat>> writer;
  std::unique_ptr<Reader<ProcessHeartbeat>> reader;
  ASSERT_TRUE(Writer<ProcessHeartbeat>::Create(*participant, &writer).ok());
  ASSERT_TRUE(Reader<ProcessHeartbeat>::Create(*participant, &reader).ok());
  participant.reset();  // the entities stay alive until the last endpoint goes
  EXPECT_TRUE(writer->Write(testing::MakeHeartbeat(1), std::chrono::milliseconds(100)).ok());
  reader.reset();
  writer.reset();  // the participant is deleted here, after its last endpoint (ASan checks the order)
}

TEST(ParticipantTest, TwoParticipantsCanShareOneTopicName) {
  ParticipantOptions options = TestParticipantOptions("shared");
  std::unique_ptr<Participant> first, second;
  ASSERT_TRUE(Participant::Create(options, &first).ok());
  ASSERT_TRUE(Participant::Create(options, &second).ok());
  std::unique_ptr<Writer<Control>> writer_a, writer_b;
  ASSERT_TRUE(Writer<Control>::Create(*first, &writer_a).ok());
  ASSERT_TRUE(Writer<Control>::Create(*first, &writer_b).ok());  // the topic is shared, not recreated
  std::unique_ptr<Reader<Control>> reader;
  ASSERT_TRUE(Reader<Control>::Create(*second, &reader).ok());
  EXPECT_TRUE(reader->WaitForMatchedWriters(2, std::chrono::seconds(10)).ok());
}

TEST(ParticipantFlagsTest, FlagsFillTheOptions) {
  ParticipantOptions options;
  CLI::App app("test");
  AddParticipantFlags(&app, &options);
  const char* argv[] = {"test",          "--dds-domain",  "42",        "--dds-prefix",
                        "exp7/",         "--dds-profile", "multihost", "--discovery-server",
                        "10.0.0.2:11811"};
  ASSERT_NO_THROW(app.parse(static_cast<int>(std::size(argv)), argv));
  EXPECT_EQ(options.domain_id, 42);
  EXPECT_EQ(options.topic_prefix, "exp7/");
  EXPECT_EQ(options.profile, "multihost");
  EXPECT_EQ(options.discovery_server, "10.0.0.2:11811");
  EXPECT_TRUE(options.Validate().ok());
}

TEST(ParticipantFlagsTest, DefaultsStayWhenNoFlagIsGiven) {
  ParticipantOptions options;
  CLI::App app("test");
  AddParticipantFlags(&app, &options);
  const char* argv[] = {"test"};
  ASSERT_NO_THROW(app.parse(1, argv));
  EXPECT_EQ(options.domain_id, 0);
  EXPECT_EQ(options.topic_prefix, "rqf/");
  EXPECT_TRUE(options.profile.empty());
}

TEST(ParticipantFlagsTest, HelpSaysTheDefaultsComeFromTheConfigNotTheStructsValues) {
  ParticipantOptions options;
  CLI::App app("test");
  AddParticipantFlags(&app, &options);
  const std::string help = app.help();
  EXPECT_NE(help.find("(default: the config's transport.domain_id)"), std::string::npos) << help;
  EXPECT_NE(help.find("(default: the config's transport.topic_prefix)"), std::string::npos) << help;
  EXPECT_EQ(help.find("INT=0"), std::string::npos) << help;
  EXPECT_EQ(help.find("TEXT=rqf/"), std::string::npos) << help;
}

TEST(ParticipantFlagsTest, RqfCtlsHelpSaysTheRunDirsLearnerElseTheBuiltInValues) {
  ParticipantOptions options;
  CLI::App app("test");
  AddParticipantFlags(&app, &options, DdsFlagDefaults::kRunDirEndpoint);
  const std::string help = app.help();
  EXPECT_NE(help.find("(default: the domain of --run-dir's learner, else 0)"), std::string::npos) << help;
  EXPECT_NE(help.find("(default: the prefix of --run-dir's learner, else rqf/)"), std::string::npos) << help;
}

}  // namespace
}  // namespace rqf::transport
