// The csv/txt layer under every reader: comments, blank lines, CRLF, strict number parsing and
// the file:line:field message layout.
#include <fstream>

#include <gtest/gtest.h>

#include "datasets/temp_dir.h"
#include "datasets/test_util.h"
#include "mdevio/datasets/text_table.h"

namespace ds = mdevio::datasets;
using mdevio::test::CaptureError;

namespace {

TEST(TextTable, CommentsBlankLinesAndCrlf) {
  mdevio::test::TempDir dir;
  const std::string p = (dir.path() / "t.csv").string();
  std::ofstream(p) << "#timestamp [ns],filename\r\n\r\n 1 , a.png\r\n# note\n2,b.png";
  const ds::TextTable t = ds::ReadTextTable(p, ds::Separator::kComma);
  ASSERT_EQ(t.comment_lines.size(), 2u);
  EXPECT_EQ(t.comment_lines[0], "timestamp [ns],filename");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0].line, 3);
  EXPECT_EQ(t.rows[0].fields, (std::vector<std::string>{"1", "a.png"}));
  EXPECT_EQ(t.rows[1].line, 5);
  std::ofstream(p) << "  1.5   2\t3  \n";
  const ds::TextTable w = ds::ReadTextTable(p, ds::Separator::kWhitespace);
  EXPECT_EQ(w.rows[0].fields, (std::vector<std::string>{"1.5", "2", "3"}));
}

TEST(TextTable, StrictNumbers) {
  EXPECT_EQ(ds::ParseInt64(" 1403715273262142976 ", "f", 1, "t"), 1403715273262142976);
  EXPECT_EQ(ds::ParseInt64("+5", "f", 1, "t"), 5);
  EXPECT_EQ(ds::ParseInt64("-5", "f", 1, "t"), -5);
  EXPECT_DOUBLE_EQ(ds::ParseDouble("-3.5e-2", "f", 1, "x"), -0.035);
  EXPECT_EQ(ds::ParseDouble("9.0874956666666655", "f", 1, "x"), 9.0874956666666655);
  for (const char* bad : {"", "1e3", "12a", "1.0", "99999999999999999999"})
    EXPECT_EQ(CaptureError([&] { ds::ParseInt64(bad, "f.csv", 7, "t"); }).line(), 7) << bad;
  for (const char* bad : {"", "abc", "1.2.3", "nan", "inf", "1e999", "0x10"})
    EXPECT_EQ(CaptureError([&] { ds::ParseDouble(bad, "f.csv", 8, "x"); }).field(), "x") << bad;
}

TEST(TextTable, MessageNamesFileLineAndField) {
  const ds::DatasetError e = CaptureError([] { ds::ParseDouble("abc", "/d/imu.csv", 12, "a_x"); });
  EXPECT_STREQ(e.what(), "/d/imu.csv:12: field 'a_x': 'abc' is not a number");
  EXPECT_EQ(e.file(), "/d/imu.csv");
  EXPECT_EQ(e.line(), 12);
  EXPECT_EQ(e.field(), "a_x");
  EXPECT_STREQ(ds::DatasetError("/d/x", 0, "", "cannot open file").what(),
               "/d/x: cannot open file");
  const ds::DatasetError missing = CaptureError([] { ds::ReadTextTable("/nonexistent.csv", ds::Separator::kComma); });
  EXPECT_EQ(missing.file(), "/nonexistent.csv");
}

TEST(TextTable, RowParserColumnCounts) {
  ds::TextTable t;
  t.path = "x.csv";
  t.rows.push_back({4, {"1", "2"}});
  t.rows.push_back({5, {"1", "2", ""}});  // trailing comma: the third column is missing
  t.rows.push_back({6, {"1", "2", "3", "4"}});
  const std::vector<std::string> cols = {"a", "b", "c"};
  ds::DatasetError e = CaptureError([&] { ds::RowParser(t, t.rows[0], cols); });
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.field(), "c");
  e = CaptureError([&] { ds::RowParser(t, t.rows[1], cols); });
  EXPECT_EQ(e.field(), "c");
  EXPECT_NE(std::string(e.what()).find("missing column"), std::string::npos);
  e = CaptureError([&] { ds::RowParser(t, t.rows[2], cols); });
  EXPECT_NE(std::string(e.what()).find("4 columns, expected 3"), std::string::npos);
}

}  // namespace
