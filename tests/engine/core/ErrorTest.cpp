#include <fv/core/Error.h>

#include <gtest/gtest.h>

// What a JSON parser says goes to the user as one printable line: the bytes of a
// damaged file it quotes are shown as \xNN, and text, UTF-8 included, as it is.
TEST(PlainJsonError, ShowsBytesThatAreNotTextAsHex) {
  EXPECT_EQ(fv::plainJsonError("[json.exception.parse_error.101] parse error at line 1, column 3: syntax error while "
                               "parsing value - invalid literal; last read: '1,\xf5'"),
            "line 1, column 3: invalid literal; last read: '1,\\xF5'");
  EXPECT_EQ(fv::plainJsonError("last read: 'a\nb\x7f'"), "last read: 'a\\x0Ab\\x7F'");
  EXPECT_EQ(fv::plainJsonError("key \"caf\xc3\xa9\" \xe2\x82\xac"), "key \"caf\xc3\xa9\" \xe2\x82\xac");
  // A lead byte without its continuation, a continuation alone, a sequence cut short.
  EXPECT_EQ(fv::plainJsonError("\xc3x \x80 \xe2\x82"), "\\xC3x \\x80 \\xE2\\x82");
}
