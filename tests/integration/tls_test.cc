// TLS and mutual TLS between grasp-server and the C++ client, with certificates made at test time.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "tests/support/example_requests.h"
#include "tests/support/server_process.h"

namespace grasp {
namespace {

class Tls : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("grasp-certs-" + std::to_string(::getpid()));
    const std::string command =
        std::string(GRASP_SOURCE_DIR) + "/tests/support/make-test-certs " + dir_.string();
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }
  static std::string File(const char* name) { return (dir_ / name).string(); }

  static bool Predicts(const test::ServerProcess& server, client::TlsOptions tls) {
    client::ClientOptions options = server.ClientOptionsFor();
    options.tls = tls;
    options.max_attempts = 20;  // the server may still be starting
    options.deadline = std::chrono::seconds(5);
    client::GraspClient client(options);
    v1::PredictGraspRequest request;
    *request.mutable_condition() = test::ExampleConditionMessage();
    v1::PredictGraspResponse response;
    return client.PredictGrasp(request, &response).ok() &&
           response.prediction().fingers_size() == 3;
  }

  static inline std::filesystem::path dir_;
};

TEST_F(Tls, TlsWorksAndAPlaintextClientIsRefused) {
  test::ServerProcess server({"--tls-cert", File("server.pem"), "--tls-key", File("server.key")});
  EXPECT_TRUE(Predicts(server, {true, File("ca.pem"), "", ""}));
  client::ClientOptions plain = server.ClientOptionsFor();
  plain.max_attempts = 1;
  plain.deadline = std::chrono::seconds(3);
  client::GraspClient plaintext(plain);
  bool serving = false;
  EXPECT_FALSE(plaintext.CheckHealth("", &serving).ok());
  // A client that trusts another CA does not accept the server's certificate.
  client::ClientOptions wrong = plain;
  wrong.tls = {true, File("other-ca.pem"), "", ""};
  client::GraspClient untrusting(wrong);
  EXPECT_FALSE(untrusting.CheckHealth("", &serving).ok());
}

// The test certificates are valid for 2 days: the server says at start that its certificate
// expires within 30 days, naming the file.
TEST_F(Tls, ACertificateThatExpiresSoonIsSaidAtStart) {
  const std::string log = (dir_ / "server.log").string();
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  ASSERT_GE(fd, 0);
  {
    test::ServerProcess server({"--tls-cert", File("server.pem"), "--tls-key", File("server.key")},
                               0, fd);
    ::close(fd);
    EXPECT_TRUE(Predicts(server, {true, File("ca.pem"), "", ""}));
  }
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("warning certificate_expiry file=" + File("server.pem") +
                      " certificate=\"expires in 1 days\""),
            std::string::npos)
      << text;
}

TEST_F(Tls, MutualTlsRequiresAClientCertificateFromTheCa) {
  test::ServerProcess server({"--tls-cert", File("server.pem"), "--tls-key", File("server.key"),
                              "--tls-client-ca", File("ca.pem")});
  EXPECT_TRUE(Predicts(server, {true, File("ca.pem"), File("client.pem"), File("client.key")}));
  client::ClientOptions anonymous = server.ClientOptionsFor();
  anonymous.tls = {true, File("ca.pem"), "", ""};
  anonymous.max_attempts = 1;
  anonymous.deadline = std::chrono::seconds(3);
  client::GraspClient without_certificate(anonymous);
  bool serving = false;
  EXPECT_FALSE(without_certificate.CheckHealth("", &serving).ok());
}

TEST(ServerFlags, TlsFlagsMustComeTogether) {
  const std::string server = GRASP_SERVER_PATH;
  EXPECT_NE(std::system((server + " --tls-cert x.pem 2>/dev/null").c_str()), 0);
  EXPECT_NE(std::system((server + " --tls-client-ca ca.pem 2>/dev/null").c_str()), 0);
}

}  // namespace
}  // namespace grasp
