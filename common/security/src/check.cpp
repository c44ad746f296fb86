// Pre-flight checks of a process's security files (artifacts.hpp): the same
// verifications Fast DDS's builtin plugins make, done first so that a bad
// file gets a message naming it instead of "initialization error".
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>

#include "kairos/security/artifacts.hpp"

namespace kairos::security {
namespace {

template <class T, void (*F)(T*)>
struct Free {
  void operator()(T* p) const { F(p); }
};
using BioPtr = std::unique_ptr<BIO, Free<BIO, BIO_free_all>>;
using X509Ptr = std::unique_ptr<X509, Free<X509, X509_free>>;
using KeyPtr = std::unique_ptr<EVP_PKEY, Free<EVP_PKEY, EVP_PKEY_free>>;
using StorePtr = std::unique_ptr<X509_STORE, Free<X509_STORE, X509_STORE_free>>;
using StoreCtxPtr = std::unique_ptr<X509_STORE_CTX, Free<X509_STORE_CTX, X509_STORE_CTX_free>>;
using Pkcs7Ptr = std::unique_ptr<PKCS7, Free<PKCS7, PKCS7_free>>;

std::string openssl_reason() {
  const unsigned long e = ERR_get_error();
  ERR_clear_error();
  if (!e) return "";
  char buf[256];
  ERR_error_string_n(e, buf, sizeof buf);
  return std::string(" (") + buf + ")";
}

void readable(const std::string& file, const std::string& role) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(file, ec)) throw SecurityError(file, "missing (" + role + ")");
  if (!fs::is_regular_file(file, ec)) throw SecurityError(file, "not a regular file (" + role + ")");
  std::ifstream in(file);
  if (!in) throw SecurityError(file, "cannot be read (" + role + "): permission denied?");
}

BioPtr open(const std::string& file) {
  BioPtr b(BIO_new_file(file.c_str(), "r"));
  if (!b) throw SecurityError(file, "cannot be opened" + openssl_reason());
  return b;
}

X509Ptr read_certificate(const std::string& file, const std::string& role) {
  readable(file, role);
  auto b = open(file);
  X509Ptr c(PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr));
  if (!c) throw SecurityError(file, "not a PEM X.509 certificate (" + role + ")" + openssl_reason());
  return c;
}

std::string name_text(const X509_NAME* n) {
  BioPtr b(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(b.get(), n, 0, XN_FLAG_RFC2253);
  char* data = nullptr;
  const long len = BIO_get_mem_data(b.get(), &data);
  return std::string(data, static_cast<std::size_t>(len));
}

std::string time_text(const ASN1_TIME* t) {
  BioPtr b(BIO_new(BIO_s_mem()));
  ASN1_TIME_print(b.get(), t);
  char* data = nullptr;
  const long len = BIO_get_mem_data(b.get(), &data);
  return std::string(data, static_cast<std::size_t>(len));
}

void within_validity(X509* c, const std::string& file, std::time_t now) {
  if (X509_cmp_time(X509_get0_notBefore(c), &now) > 0)
    throw SecurityError(file, "certificate not valid before " + time_text(X509_get0_notBefore(c)));
  if (X509_cmp_time(X509_get0_notAfter(c), &now) < 0)
    throw SecurityError(file, "certificate expired on " + time_text(X509_get0_notAfter(c)));
}

StorePtr store_of(X509* ca) {
  StorePtr s(X509_STORE_new());
  X509_STORE_add_cert(s.get(), ca);
  return s;
}

// The S/MIME document's signed content, verified against `ca`.
std::string verified_content(const std::string& file, const std::string& role, X509* ca, const std::string& ca_file,
                             std::time_t now) {
  readable(file, role);
  auto in = open(file);
  BIO* content_raw = nullptr;
  Pkcs7Ptr p7(SMIME_read_PKCS7(in.get(), &content_raw));
  BioPtr content(content_raw);
  if (!p7) throw SecurityError(file, "not an S/MIME signed document (" + role + ")" + openssl_reason());
  auto store = store_of(ca);
  X509_VERIFY_PARAM_set_time(X509_STORE_get0_param(store.get()), now);
  BioPtr out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1)
    throw SecurityError(file, "signature does not verify against the permissions CA " + ca_file +
                                  ": the document was changed after signing, or signed by another CA (" + role + ")" +
                                  openssl_reason());
  char* data = nullptr;
  const long len = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(len));
}

// "2026-12-12T10:57:00" (optionally with a zone suffix Z) -> time_t (UTC).
std::time_t parse_iso(const std::string& text, const std::string& file) {
  std::tm tm{};
  if (!strptime(text.c_str(), "%Y-%m-%dT%H:%M:%S", &tm)) throw SecurityError(file, "bad date '" + text + "' in <validity>");
  return timegm(&tm);
}

std::string squash(std::string s) {  // "CN=a, O=b" == "CN=a,O=b"
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (!(s[i] == ' ' && i > 0 && s[i - 1] == ',')) out += s[i];
  return out;
}

}  // namespace

void check_identity(const IdentityFiles& f, std::chrono::system_clock::time_point when) {
  const std::time_t now = std::chrono::system_clock::to_time_t(when);
  ERR_clear_error();

  // Identity: CA, certificate issued by it and within validity, matching key.
  auto id_ca = read_certificate(f.identity_ca, "identity CA certificate");
  within_validity(id_ca.get(), f.identity_ca, now);
  auto cert = read_certificate(f.certificate, "identity certificate of " + f.identity);
  within_validity(cert.get(), f.certificate, now);
  {
    auto store = store_of(id_ca.get());
    StoreCtxPtr ctx(X509_STORE_CTX_new());
    X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr);
    X509_STORE_CTX_set_time(ctx.get(), 0, now);
    if (X509_verify_cert(ctx.get()) != 1)
      throw SecurityError(f.certificate, "not issued by the identity CA " + f.identity_ca + " (" +
                                             name_text(X509_get_subject_name(id_ca.get())) + "): " +
                                             X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get())));
  }
  readable(f.private_key, "private key of " + f.identity);
  {
    auto b = open(f.private_key);
    KeyPtr key(PEM_read_bio_PrivateKey(b.get(), nullptr, nullptr, nullptr));
    if (!key) throw SecurityError(f.private_key, "not a PEM private key (or it is encrypted)" + openssl_reason());
    if (X509_check_private_key(cert.get(), key.get()) != 1)
      throw SecurityError(f.private_key, "does not match the certificate " + f.certificate + openssl_reason());
  }

  // Access control: both documents signed by the permissions CA.
  auto perm_ca = read_certificate(f.permissions_ca, "permissions CA certificate");
  within_validity(perm_ca.get(), f.permissions_ca, now);
  const std::string governance = verified_content(f.governance, "governance", perm_ca.get(), f.permissions_ca, now);
  if (governance.find("<domain_access_rules>") == std::string::npos)
    throw SecurityError(f.governance, "signed, but not a governance document (no <domain_access_rules>)");
  const std::string permissions = verified_content(f.permissions, "permissions of " + f.identity, perm_ca.get(), f.permissions_ca, now);

  // A grant for this certificate's subject, within its validity.
  const std::string subject = squash(name_text(X509_get_subject_name(cert.get())));
  static const std::regex grant_re(R"(<grant[^>]*>([\s\S]*?)</grant>)");
  static const std::regex subject_re(R"(<subject_name>\s*([^<]*?)\s*</subject_name>)");
  static const std::regex before_re(R"(<not_before>\s*([^<]*?)\s*</not_before>)");
  static const std::regex after_re(R"(<not_after>\s*([^<]*?)\s*</not_after>)");
  bool found = false;
  for (std::sregex_iterator it(permissions.begin(), permissions.end(), grant_re), end; it != end; ++it) {
    const std::string body = (*it)[1].str();
    std::smatch m;
    if (!std::regex_search(body, m, subject_re) || squash(m[1].str()) != subject) continue;
    found = true;
    std::smatch b, a;
    if (!std::regex_search(body, b, before_re) || !std::regex_search(body, a, after_re))
      throw SecurityError(f.permissions, "the grant for " + subject + " has no <validity>");
    if (now < parse_iso(b[1].str(), f.permissions))
      throw SecurityError(f.permissions, "the grant for " + subject + " is not valid before " + b[1].str() + " UTC");
    if (now >= parse_iso(a[1].str(), f.permissions))
      throw SecurityError(f.permissions, "the grant for " + subject + " expired on " + a[1].str() + " UTC");
  }
  if (!found)
    throw SecurityError(f.permissions, "no grant for the certificate's subject " + subject + " (certificate " + f.certificate +
                                           "): these permissions belong to another identity");
}

}  // namespace kairos::security
