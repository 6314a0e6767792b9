// Status, StatusOr and the exit codes a process derives from them.
#include "common/status.h"

#include <memory>

#include <gtest/gtest.h>

namespace rqf {
namespace {

StatusOr<int> Half(int x) {
  if (x % 2 != 0) return InvalidArgumentError("odd: " + std::to_string(x));
  return x / 2;
}

StatusOr<int> Quarter(int x) {
  RQF_ASSIGN_OR_RETURN(const int half, Half(x));
  RQF_ASSIGN_OR_RETURN(const int quarter, Half(half));
  return quarter;
}

Status CheckEven(int x) {
  RQF_RETURN_IF_ERROR(Half(x).status());
  return Status::Ok();
}

TEST(StatusTest, DefaultIsOkAndPrintsOk) {
  const Status status;
  EXPECT_TRUE(status.ok());
  EXPECT_EQ(status.ToString(), "OK");
  EXPECT_EQ(ExitCodeFor(status), 0);
}

TEST(StatusTest, ErrorPrintsCodeNameAndMessage) {
  EXPECT_EQ(IoError("disk full").ToString(), "IoError: disk full");
  EXPECT_EQ(DataLossError("bad crc at offset 12").ToString(), "DataLoss: bad crc at offset 12");
}

TEST(StatusTest, UsageErrorsExitWithTwoAndOthersWithOne) {
  EXPECT_EQ(ExitCodeFor(InvalidArgumentError("x")), 2);
  EXPECT_EQ(ExitCodeFor(NotFoundError("x")), 2);
  EXPECT_EQ(ExitCodeFor(IoError("x")), 1);
  EXPECT_EQ(ExitCodeFor(InternalError("x")), 1);
  EXPECT_EQ(ExitCodeFor(DataLossError("x")), 1);
  EXPECT_EQ(ExitCodeFor(FailedPreconditionError("x")), 1);
}

TEST(StatusTest, AnnotatePrefixesContextAndKeepsTheCode) {
  const Status status = NotFoundError("no such file").Annotate("loading configs/x.textproto");
  EXPECT_EQ(status.code(), StatusCode::kNotFound);
  EXPECT_EQ(status.message(), "loading configs/x.textproto: no such file");
  EXPECT_TRUE(Status::Ok().Annotate("ignored").ok());
}

TEST(StatusOrTest, HoldsAValueOrAnError) {
  const StatusOr<int> value = Half(8);
  ASSERT_TRUE(value.ok());
  EXPECT_EQ(*value, 4);
  EXPECT_TRUE(value.status().ok());
  const StatusOr<int> error = Half(3);
  ASSERT_FALSE(error.ok());
  EXPECT_EQ(error.status().message(), "odd: 3");
}

TEST(StatusOrTest, MacrosPropagateTheFirstError) {
  EXPECT_EQ(*Quarter(8), 2);
  EXPECT_EQ(Quarter(6).status().message(), "odd: 3");
  EXPECT_EQ(Quarter(5).status().message(), "odd: 5");
  EXPECT_TRUE(CheckEven(2).ok());
  EXPECT_EQ(CheckEven(1).code(), StatusCode::kInvalidArgument);
}

TEST(StatusOrTest, HoldsMoveOnlyValues) {
  StatusOr<std::unique_ptr<int>> owned = std::make_unique<int>(7);
  ASSERT_TRUE(owned.ok());
  std::unique_ptr<int> taken = std::move(owned).value();
  EXPECT_EQ(*taken, 7);
}

TEST(StatusOrDeathTest, ValueOfAnErrorAborts) {
  const StatusOr<int> error = Half(3);
  EXPECT_DEATH((void)error.value(), "");
}

}  // namespace
}  // namespace rqf
