// The shared text formats (events/text_formats.h): a CSV field reads back as the value it was
// written from, whatever it holds; a JSON string escapes what JSON requires.
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "text_formats.h"

using namespace dem;

TEST_CASE("a CSV field reads back as its value, quoted only when it must be", "[text]") {
  const std::vector<std::string> values = {"plain", "", "a,b", "say \"hi\"", "\"", ",", "two\nlines", "1e-07"};
  std::string line;
  for (std::size_t i = 0; i < values.size(); ++i) line.append(i ? "," : "").append(text::csv_field(values[i]));
  CHECK(text::csv_fields(line) == values);
  CHECK(text::csv_field("plain") == "plain");
  CHECK(text::csv_field("a,b") == "\"a,b\"");
  CHECK(text::csv_field("say \"hi\"") == "\"say \"\"hi\"\"\"");
}

TEST_CASE("a JSON string escapes quotes, backslashes and control characters", "[text]") {
  CHECK(text::json_string("") == "\"\"");
  CHECK(text::json_string("a\"b\\c") == "\"a\\\"b\\\\c\"");
  CHECK(text::json_string("one\ntwo\tthree") == "\"one\\ntwo\\u0009three\"");
  CHECK(text::json_string("μm") == "\"μm\"");  // UTF-8 passes as it is
}
