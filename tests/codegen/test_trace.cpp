// The trace reader: accepted layouts, and malformed input rejected with the right line number.
#include <gtest/gtest.h>

#include <sstream>

#include "codegen/trace/trace.hpp"

namespace needle::codegen {
namespace {

Trace parse(const std::string& text) {
  std::istringstream in(text);
  return parse_trace(in, "test.csv");
}

// The line number a malformed input is reported at (0 if it parsed).
int error_line(const std::string& text, std::string* message = nullptr) {
  try {
    parse(text);
  } catch (const TraceError& e) {
    if (message != nullptr) *message = e.what();
    return e.line();
  }
  return 0;
}

TEST(TraceReader, ReadsPositionsCommentsAndIrregularRows) {
  const Trace t = parse(
      "# recorded 2024\n\nt_s,x_mm,y_mm,z_mm\r\n0.0,1,2,3\n# gap follows\n0.5, -1.5 "
      ",2e-3,3\n7.25,0,0,0\n");
  ASSERT_EQ(t.size(), 3u);
  EXPECT_FALSE(t.has_angles);
  EXPECT_EQ(t.axis_count(), 3);
  EXPECT_DOUBLE_EQ(t.t_s[1], 0.5);
  EXPECT_DOUBLE_EQ(t.value(1, 0), -1.5);
  EXPECT_DOUBLE_EQ(t.value(1, 1), 2e-3);
  EXPECT_DOUBLE_EQ(t.t_s[2], 7.25);
  ASSERT_EQ(t.comments.size(), 2u);
  EXPECT_EQ(t.comments[0], "recorded 2024");
}

TEST(TraceReader, ReadsAnglesInAnyColumnOrder) {
  const Trace t = parse("c_deg,t_s,z_mm,y_mm,x_mm,a_deg,b_deg\n179.5,1.0,3,2,1,10,20\n");
  ASSERT_TRUE(t.has_angles);
  EXPECT_DOUBLE_EQ(t.value(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(t.value(0, 2), 3.0);
  EXPECT_DOUBLE_EQ(t.value(0, 3), 10.0);
  EXPECT_DOUBLE_EQ(t.value(0, 5), 179.5);
  EXPECT_STREQ(Trace::axis_name(5), "c_deg");
}

TEST(TraceReader, RejectsMalformedInputWithItsLineNumber) {
  std::string message;
  EXPECT_EQ(error_line("t_s,x_mm,y_mm\n0,1,2\n", &message), 1);
  EXPECT_NE(message.find("test.csv:1"), std::string::npos) << message;
  EXPECT_EQ(error_line("# c\nt_s,x_mm,y_mm,z_mm,q_mm\n"), 2);  // unknown column
  EXPECT_EQ(error_line("t_s,x_mm,y_mm,z_mm,x_mm\n"), 1);       // duplicate column
  EXPECT_EQ(error_line("t_s,x_mm,y_mm,z_mm,a_deg\n"), 1);      // angles come in threes
  EXPECT_EQ(error_line("t_s,x_mm,y_mm,z_mm\n0,1,2,3\n1,1,abc,3\n", &message), 3);  // non-numeric
  EXPECT_NE(message.find("y_mm"), std::string::npos) << message;
  EXPECT_EQ(error_line("t_s,x_mm,y_mm,z_mm\n0,1,2,3\n1,1,2.5x,3\n"), 3);  // trailing garbage
  EXPECT_EQ(error_line("t_s,x_mm,y_mm,z_mm\n0,1,2,3\n1,1,nan,3\n"), 3);   // NaN
  EXPECT_EQ(error_line("t_s,x_mm,y_mm,z_mm\n0,1,2,3\n1,1,inf,3\n"), 3);   // infinite
  EXPECT_EQ(error_line("t_s,x_mm,y_mm,z_mm\n0,1,2,3\n\n# x\n0,1,2,3\n", &message),
            5);  // time not increasing
  EXPECT_NE(message.find("does not increase"), std::string::npos) << message;
  EXPECT_EQ(error_line("t_s,x_mm,y_mm,z_mm\n0,1,2,3\n-1,1,2,3\n"), 3);  // time decreasing
  EXPECT_EQ(error_line("t_s,x_mm,y_mm,z_mm\n0,1,2\n"), 2);              // too few fields
  EXPECT_EQ(error_line("t_s,x_mm,y_mm,z_mm\n0,1,2,3,\n"), 2);           // trailing comma
  EXPECT_EQ(error_line("t_s,x_mm,y_mm,z_mm\n0,1,,3\n"), 2);             // empty field
  EXPECT_EQ(error_line("# only comments\n"), 1);                        // no header
  EXPECT_EQ(error_line(""), 0 + 0) << "empty input has no line";
}

// A broken field is quoted, not copied whole into the message (a line can be megabytes).
TEST(TraceReader, ErrorMessagesQuoteABadFieldTruncated) {
  std::string message;
  const std::string huge(1 << 20, '7');
  EXPECT_EQ(error_line("t_s,x_mm,y_mm,z_mm\n0,1,2,3\n1,1," + huge + "x,3\n", &message), 3);
  EXPECT_LT(message.size(), 300u) << message.substr(0, 300);
  EXPECT_NE(message.find("bytes)"), std::string::npos) << message.substr(0, 300);
  EXPECT_EQ(error_line("t_s,x_mm,y_mm,z_mm," + huge + "\n", &message), 1);
  EXPECT_LT(message.size(), 300u);
}

TEST(TraceReader, WriterRoundTripsExactly) {
  Trace t;
  t.has_angles = true;
  t.comments = {"synthetic"};
  t.t_s = {0.1, 0.1 + 1.0 / 60.0, 12345.678901234567};
  t.position_mm = {{1.0 / 3.0, -2.0, 1e-17}, {4, 5, 6}, {7, 8, 9}};
  t.abc_deg = {{179.99999999999997, -0.5, 3}, {1, 2, 3}, {4, 5, 6}};
  std::ostringstream out;
  write_trace(t, out);
  const Trace back = parse(out.str());
  ASSERT_EQ(back.size(), t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_EQ(back.t_s[i], t.t_s[i]);
    for (int a = 0; a < 6; ++a) EXPECT_EQ(back.value(i, a), t.value(i, a));
  }
  EXPECT_EQ(back.comments, t.comments);
  EXPECT_THROW(read_trace("/nonexistent/trace.csv"), TraceError);
}

}  // namespace
}  // namespace needle::codegen
