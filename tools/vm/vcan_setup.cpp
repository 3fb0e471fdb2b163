// i2a-vm-vcan-setup NAME MTU: creates a vcan interface with that MTU (16 for
// classic CAN, 72 for CAN FD) and sets it up, through rtnetlink -- what
// `ip link add NAME type vcan && ip link set NAME mtu MTU up` does, for the
// test VM whose busybox `ip` cannot add links.
#include <linux/if.h>
#include <linux/if_link.h>
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace {

struct Request {
  nlmsghdr header;
  ifinfomsg info;
  char attributes[256];
};

rtattr* add_attribute(Request* r, unsigned short type, const void* data, size_t size) {
  rtattr* a = reinterpret_cast<rtattr*>(reinterpret_cast<char*>(r) + NLMSG_ALIGN(r->header.nlmsg_len));
  a->rta_type = type;
  a->rta_len = static_cast<unsigned short>(RTA_LENGTH(size));
  if (size > 0) std::memcpy(reinterpret_cast<char*>(a) + RTA_LENGTH(0), data, size);
  r->header.nlmsg_len = static_cast<__u32>(NLMSG_ALIGN(r->header.nlmsg_len) + RTA_ALIGN(a->rta_len));
  return a;
}

int talk(int fd, Request* r, const char* what) {
  if (send(fd, r, r->header.nlmsg_len, 0) < 0) {
    std::fprintf(stderr, "vcan-setup: %s: send: %s\n", what, strerror(errno));
    return 1;
  }
  char reply[512];
  const ssize_t n = recv(fd, reply, sizeof(reply), 0);
  if (n < static_cast<ssize_t>(sizeof(nlmsghdr))) {
    std::fprintf(stderr, "vcan-setup: %s: no reply\n", what);
    return 1;
  }
  const nlmsghdr* h = reinterpret_cast<const nlmsghdr*>(reply);
  if (h->nlmsg_type == NLMSG_ERROR) {
    const nlmsgerr* e = reinterpret_cast<const nlmsgerr*>(reply + NLMSG_HDRLEN);
    if (e->error != 0) {
      std::fprintf(stderr, "vcan-setup: %s: %s\n", what, strerror(-e->error));
      return 1;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: i2a-vm-vcan-setup NAME MTU\n");
    return 2;
  }
  const char* name = argv[1];
  const unsigned mtu = static_cast<unsigned>(std::strtoul(argv[2], nullptr, 10));
  const int fd = socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, NETLINK_ROUTE);
  if (fd < 0) {
    std::fprintf(stderr, "vcan-setup: socket(AF_NETLINK): %s\n", strerror(errno));
    return 1;
  }
  Request r{};
  r.header.nlmsg_len = NLMSG_LENGTH(sizeof(ifinfomsg));
  r.header.nlmsg_type = RTM_NEWLINK;
  r.header.nlmsg_flags = NLM_F_REQUEST | NLM_F_ACK | NLM_F_CREATE | NLM_F_EXCL;
  r.info.ifi_family = AF_UNSPEC;
  r.info.ifi_flags = IFF_UP;
  r.info.ifi_change = IFF_UP;
  add_attribute(&r, IFLA_IFNAME, name, std::strlen(name) + 1);
  add_attribute(&r, IFLA_MTU, &mtu, sizeof(mtu));
  rtattr* linkinfo = add_attribute(&r, IFLA_LINKINFO, nullptr, 0);
  add_attribute(&r, IFLA_INFO_KIND, "vcan", 4);
  linkinfo->rta_len = static_cast<unsigned short>(reinterpret_cast<char*>(&r) + r.header.nlmsg_len -
                                                  reinterpret_cast<char*>(linkinfo));
  const int status = talk(fd, &r, "RTM_NEWLINK");
  close(fd);
  if (status == 0) std::printf("vcan-setup: %s up, mtu %u\n", name, mtu);
  return status;
}
