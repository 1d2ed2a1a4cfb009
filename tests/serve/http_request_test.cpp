// The HTTP/1.1 request parser (serve/http_request.hpp) without sockets:
// what it accepts, what it refuses and with which status, that it refuses as
// soon as the bytes show it (not at the end of a request that never ends),
// and that random bytes in random pieces never crash or hang it and give
// the same result as the same bytes at once.
#include "gearshift/serve/http_request.hpp"

#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "randomized_budget.hpp"

namespace gearshift::serve {
namespace {

using Status = HttpRequestParser::Status;

const std::string kGet = "GET /api/trace?since=5&max=10 HTTP/1.1\r\nHost: 127.0.0.1:8765\r\n\r\n";

std::string post(const std::string& extra_headers, const std::string& body) {
  return "POST /api/gearbox HTTP/1.1\r\nHost: 127.0.0.1:8765\r\n" + extra_headers +
         "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
}

// The status a whole request is refused with (0: not refused).
int refusal_status(const std::string& bytes) {
  HttpRequestParser parser;
  return parser.feed(bytes) == Status::Failed ? parser.error().status : 0;
}

TEST(HttpRequestParser, ParsesARequestLineHeadersAndQuery) {
  HttpRequestParser parser;
  ASSERT_EQ(parser.feed(kGet), Status::Complete);
  const HttpRequest& r = parser.request();
  EXPECT_EQ(r.method, "GET");
  EXPECT_EQ(r.target, "/api/trace?since=5&max=10");
  EXPECT_EQ(r.path, "/api/trace");
  EXPECT_EQ(r.query, "since=5&max=10");
  EXPECT_EQ(r.minor_version, 1);
  ASSERT_EQ(r.headers.size(), 1U);
  EXPECT_EQ(r.header("host"), "127.0.0.1:8765") << "names compare case-insensitively";
  EXPECT_FALSE(r.header("Origin").has_value());
  EXPECT_TRUE(r.keep_alive());
  EXPECT_TRUE(r.body.empty());
}

TEST(HttpRequestParser, ABodyIsTakenByItsContentLengthAndPipelinedRequestsFollow) {
  const std::string body = R"({"gearbox": "c514"})";
  HttpRequestParser parser;
  ASSERT_EQ(parser.feed(post("X-Gearshift-Token:  abc \t\r\n", body) + kGet), Status::Complete);
  EXPECT_EQ(parser.request().body, body);
  EXPECT_EQ(parser.request().header("X-Gearshift-Token"), "abc") << "blanks around are not part";
  const HttpRequest first = parser.take();
  EXPECT_EQ(first.method, "POST");
  ASSERT_EQ(parser.status(), Status::Complete) << "the second was buffered behind it";
  EXPECT_EQ(parser.take().path, "/api/trace");
  EXPECT_EQ(parser.status(), Status::NeedMore);
  EXPECT_FALSE(parser.in_request());
}

TEST(HttpRequestParser, ByteByByteGivesTheSameRequest) {
  HttpRequestParser parser;
  const std::string bytes = post("", "{}");
  for (std::size_t i = 0; i + 1 < bytes.size(); ++i) {
    ASSERT_EQ(parser.feed(bytes.substr(i, 1)), Status::NeedMore) << "after byte " << i;
    EXPECT_TRUE(parser.in_request());
  }
  ASSERT_EQ(parser.feed(bytes.substr(bytes.size() - 1)), Status::Complete);
  EXPECT_EQ(parser.request().body, "{}");
}

TEST(HttpRequestParser, ANulOrAnotherControlCharacterInAHeaderIsRefused) {
  const std::string token = "0123456789abcdef";
  for (const std::string& value :
       {token + std::string(1, '\0'), token + std::string(1, '\0') + "junk", token + "\x01",
        token + "\x7f", std::string(1, '\0') + token, token + "\rX"}) {
    EXPECT_EQ(refusal_status(post("X-Gearshift-Token: " + value + "\r\n", "{}")), 400)
        << "value " << ::testing::PrintToString(value);
  }
  EXPECT_EQ(refusal_status(post(std::string("X-Gear\0shift: 1\r\n", 17), "{}")), 400);
  EXPECT_EQ(refusal_status(post("Bad Name: 1\r\n", "{}")), 400);
  EXPECT_EQ(refusal_status(post(" folded: 1\r\n", "{}")), 400);
  EXPECT_EQ(refusal_status(post("NoColon\r\n", "{}")), 400);
  EXPECT_EQ(refusal_status(post("X-Tab: a\tb\r\n", "{}")), 0) << "a tab inside is allowed";
  EXPECT_EQ(refusal_status(post("X-Utf8: \xc3\xa4\r\n", "{}")), 0) << "bytes >= 0x80 are allowed";
}

TEST(HttpRequestParser, ANulInTheHeadIsRefusedAsSoonAsItsLineEnds) {
  HttpRequestParser parser;
  EXPECT_EQ(parser.feed("POST /api/disable HTTP/1.1\r\nHost: h\r\n"), Status::NeedMore);
  EXPECT_EQ(parser.feed(std::string("X-Gearshift-Token: a\0b\r\n", 24)), Status::Failed)
      << "not only when the head is complete";
  EXPECT_EQ(parser.error().status, 400);
  EXPECT_NE(parser.error().reason.find("X-Gearshift-Token"), std::string::npos)
      << parser.error().reason;
}

TEST(HttpRequestParser, ContentLengthsMustBeDecimalAndAgree) {
  const std::string head = "POST / HTTP/1.1\r\nHost: h\r\n";
  EXPECT_EQ(refusal_status(head + "Content-Length: 2\r\nContent-Length: 3\r\n\r\n{}}"), 400);
  EXPECT_EQ(refusal_status(head + "Content-Length: 2, 3\r\n\r\n{}}"), 400);
  for (const std::string bad : {"+2", "-2", "0x2", "2.0", "2 2", "", "two", "2;"}) {
    EXPECT_EQ(refusal_status(head + "Content-Length: " + bad + "\r\n\r\n{}"), 400) << bad;
  }
  HttpRequestParser same;
  ASSERT_EQ(same.feed(head + "Content-Length: 2\r\ncontent-length: 2, 2\r\n\r\n{}"),
            Status::Complete);
  EXPECT_EQ(same.request().body, "{}");
  HttpRequestParser two_different;
  ASSERT_EQ(two_different.feed(head + "Content-Length: 2\r\nContent-Length: 20\r\n\r\n"),
            Status::Failed);
  EXPECT_NE(two_different.error().reason.find("two different Content-Length"), std::string::npos)
      << two_different.error().reason;
}

TEST(HttpRequestParser, ABodyOverTheLimitIsRefusedBeforeItArrives) {
  HttpRequestParser parser;
  EXPECT_EQ(parser.feed("POST / HTTP/1.1\r\nHost: h\r\nContent-Length: 65537\r\n\r\n"),
            Status::Failed);
  EXPECT_EQ(parser.error().status, 413);
  EXPECT_EQ(refusal_status("POST / HTTP/1.1\r\nHost: h\r\nContent-Length: "
                           "99999999999999999999999999\r\n\r\n"),
            413);
  HttpRequestParser at_limit;
  EXPECT_EQ(at_limit.feed("POST / HTTP/1.1\r\nHost: h\r\nContent-Length: 65536\r\n\r\n" +
                          std::string(65536, ' ')),
            Status::Complete);
}

TEST(HttpRequestParser, TransferEncodingIsLengthRequired) {
  EXPECT_EQ(refusal_status("POST / HTTP/1.1\r\nHost: h\r\nTransfer-Encoding: chunked\r\n\r\n"),
            411);
  EXPECT_EQ(refusal_status("GET / HTTP/1.1\r\nHost: h\r\nContent-Length: 0\r\n"
                           "Transfer-Encoding: identity\r\n\r\n"),
            411);
}

TEST(HttpRequestParser, ARequestLineOrHeadersOverTheLimitAreRefusedBeforeTheyEnd) {
  HttpRequestParser line;
  EXPECT_EQ(line.feed("GET /" + std::string(8 * 1024, 'a')), Status::Failed)
      << "no line end needed";
  EXPECT_EQ(line.error().status, 414);
  HttpRequestParser headers;
  EXPECT_EQ(headers.feed("GET / HTTP/1.1\r\nHost: h\r\nX-Big: " + std::string(16 * 1024, 'a')),
            Status::Failed);
  EXPECT_EQ(headers.error().status, 431);
  std::string many = "GET / HTTP/1.1\r\nHost: h\r\n";
  for (int i = 0; i < 64; ++i) {
    many += "X-" + std::to_string(i) + ": 1\r\n";
  }
  EXPECT_EQ(refusal_status(many + "\r\n"), 431);
}

TEST(HttpRequestParser, HostIsRequiredOnceInHttp11) {
  EXPECT_EQ(refusal_status("GET / HTTP/1.1\r\n\r\n"), 400);
  EXPECT_EQ(refusal_status("GET / HTTP/1.1\r\nHost: a\r\nHost: b\r\n\r\n"), 400);
  HttpRequestParser old;
  ASSERT_EQ(old.feed("GET / HTTP/1.0\r\n\r\n"), Status::Complete);
  EXPECT_EQ(old.request().minor_version, 0);
  EXPECT_FALSE(old.request().keep_alive());
}

TEST(HttpRequestParser, MalformedRequestLinesAreRefused) {
  for (const std::string line :
       {"GET / HTTP/1.1 extra", "GET  / HTTP/1.1", "GET /", "GET http://evil/ HTTP/1.1",
        "GET * HTTP/1.1", "G(T / HTTP/1.1", "GET / HTTP/1", "GET / http/1.1", "GET /\x01 HTTP/1.1",
        "GET /\xc3\xa4 HTTP/1.1", "\x16\x03\x01\x02\x01 garbage"}) {
    EXPECT_EQ(refusal_status(line + std::string("\r\nHost: h\r\n\r\n")), 400)
        << ::testing::PrintToString(line);
  }
  EXPECT_EQ(refusal_status("GET / HTTP/2.0\r\nHost: h\r\n\r\n"), 505);
  EXPECT_EQ(refusal_status("GET / HTTP/1.1\nHost: h\n\n"), 400) << "bare LF";
}

TEST(HttpRequestParser, ConnectionAndExpectHeadersAreHonoured) {
  HttpRequestParser close;
  ASSERT_EQ(close.feed("GET / HTTP/1.1\r\nHost: h\r\nConnection: Close\r\n\r\n"), Status::Complete);
  EXPECT_FALSE(close.request().keep_alive());
  HttpRequestParser keep;
  ASSERT_EQ(keep.feed("GET / HTTP/1.0\r\nConnection: keep-alive\r\n\r\n"), Status::Complete);
  EXPECT_TRUE(keep.request().keep_alive());
  HttpRequestParser expect;
  ASSERT_EQ(expect.feed("POST / HTTP/1.1\r\nHost: h\r\nExpect: 100-continue\r\n"
                        "Content-Length: 2\r\n\r\n"),
            Status::NeedMore);
  EXPECT_TRUE(expect.awaits_continue());
  ASSERT_EQ(expect.feed("{}"), Status::Complete);
  EXPECT_FALSE(expect.awaits_continue());
}

TEST(HttpRequestParser, QueryStringsAreDecoded) {
  const auto decoded = decode_query("since=5&max=%31%30&&a+b=c%2Bd&flag");
  ASSERT_EQ(decoded.index(), 0U);
  const QueryParameters& p = std::get<0>(decoded);
  ASSERT_EQ(p.size(), 4U);
  EXPECT_EQ(p[0], std::make_pair(std::string("since"), std::string("5")));
  EXPECT_EQ(p[1], std::make_pair(std::string("max"), std::string("10")));
  EXPECT_EQ(p[2], std::make_pair(std::string("a b"), std::string("c+d")));
  EXPECT_EQ(p[3], std::make_pair(std::string("flag"), std::string()));
  for (const std::string bad : {"since=%", "since=%4", "since=%zz", "%g0=1"}) {
    EXPECT_EQ(decode_query(bad).index(), 1U) << bad;
  }
}

// ---------------------------------------------------------------- fuzz

// The parser's verdict on `bytes` fed in pieces of random sizes: the status,
// the error's status, and the requests completed on the way.
struct Verdict {
  Status status{Status::NeedMore};
  int error_status{0};
  std::vector<std::string> requests;  // method, target and body of each
  bool operator==(const Verdict&) const = default;
};

Verdict parse_in_pieces(const std::string& bytes, std::mt19937& rng, bool whole) {
  HttpRequestParser parser;
  Verdict verdict;
  std::size_t at = 0;
  std::uniform_int_distribution<std::size_t> piece(1, 40);
  while (at < bytes.size() && parser.status() != Status::Failed) {
    const std::size_t n = whole ? bytes.size() : std::min(piece(rng), bytes.size() - at);
    (void)parser.feed(std::string_view(bytes).substr(at, n));
    at += n;
    // Bounded: every request takes at least its request line's bytes.
    while (parser.status() == Status::Complete) {
      const HttpRequest r = parser.take();
      verdict.requests.push_back(r.method + " " + r.target + " " + r.body);
    }
  }
  verdict.status = parser.status();
  verdict.error_status = parser.status() == Status::Failed ? parser.error().status : 0;
  return verdict;
}

TEST(HttpRequestParser, RandomBytesInRandomPiecesNeverCrashAndGiveTheWholeBytesVerdict) {
  const int cases = testing_support::randomized_runs(20000, 2000);
  std::mt19937 rng(20240918U);
  const std::vector<std::string> seeds{kGet, post("", R"({"gearbox": "c514"})") + kGet,
                                       post("Expect: 100-continue\r\n", "{}")};
  std::uniform_int_distribution<int> byte(0, 255);
  int completed = 0;
  int refused = 0;
  for (int i = 0; i < cases; ++i) {
    std::string bytes;
    if (i % 2 == 0) {
      bytes.resize(std::uniform_int_distribution<std::size_t>(0, 300)(rng));
      for (char& c : bytes) {
        // Mostly the bytes of the head's syntax, so the parser gets far.
        constexpr std::string_view kSyntax = "GET /:\r\n HTTP/1.1Content-Length0123456789\0";
        c = byte(rng) < 128 ? static_cast<char>(byte(rng))
                            : kSyntax[static_cast<std::size_t>(byte(rng)) % kSyntax.size()];
      }
    } else {
      bytes = seeds[static_cast<std::size_t>(i) % seeds.size()];
      const int flips = std::uniform_int_distribution<int>(1, 4)(rng);
      for (int f = 0; f < flips; ++f) {
        bytes[std::uniform_int_distribution<std::size_t>(0, bytes.size() - 1)(rng)] =
            static_cast<char>(byte(rng));
      }
    }
    const Verdict whole = parse_in_pieces(bytes, rng, true);
    const Verdict pieces = parse_in_pieces(bytes, rng, false);
    ASSERT_EQ(whole, pieces) << "case " << i << ": " << ::testing::PrintToString(bytes);
    if (whole.status == Status::Failed) {
      ++refused;
      EXPECT_TRUE(whole.error_status >= 400 && whole.error_status < 600) << whole.error_status;
    }
    completed += static_cast<int>(whole.requests.size());
  }
  RecordProperty("cases", cases);
  RecordProperty("requests_completed", completed);
  RecordProperty("refused", refused);
  EXPECT_GT(completed, cases / 20) << "the mutations leave some requests valid";
  EXPECT_GT(refused, cases / 4);
}

}  // namespace
}  // namespace gearshift::serve
