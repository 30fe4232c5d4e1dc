// A ROS 2 peer on eProsima Fast DDS (Debian's libfastrtps-dev), the DDS under rmw_fastrtps,
// ROS 2's default: it speaks ROS 2's topic and type naming (rt/, rq/…Request, rr/…Reply,
// lfd_msgs::srv::dds_::RegisterClouds_Request_) and rmw_fastrtps's request/reply
// correlation (a reply's related sample identity is its request's sample identity).
//
// Messages go in and out as files of CDR bytes with their encapsulation header, so that the
// Rust test that drives this peer writes and checks them with lfd_msgs:
//
//   fastdds_peer cloud-in TOPIC OUT.cdr                 take one PointCloud2, write it
//   fastdds_peer cloud-out TOPIC IN.cdr SECONDS         publish a PointCloud2 at 10 Hz
//   fastdds_peer call SERVICE TYPE IN.cdr OUT.cdr       TYPE: RegisterClouds or GetDemo
//   fastdds_peer execute ACTION IN.cdr OUT_DIR          ExecuteTask: the goal from IN.cdr;
//                                                       feedback-K.cdr, status, result.cdr
//
// Every participant is restricted to 127.0.0.1 (UDP, initial peers on loopback). Exits 0 on
// success; on a timeout or an error it says what on stderr and exits 1.

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/rtps/common/WriteParams.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "lfd_interopPubSubTypes.h"

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::SerializedPayload_t;
using eprosima::fastrtps::rtps::WriteParams;
using Clock = std::chrono::steady_clock;

namespace {

[[noreturn]] void fail(const std::string& what) {
  std::cerr << "fastdds_peer: " << what << std::endl;
  std::exit(1);
}

std::vector<char> read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) fail("cannot read " + path);
  return std::vector<char>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

void write_file(const std::string& path, const SerializedPayload_t& p) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(p.data), p.length);
  if (!f) fail("cannot write " + path);
}

// Decodes CDR bytes (with the encapsulation header) into `value` of type support `ts`.
template <class T>
void from_cdr(TopicDataType& ts, const std::vector<char>& bytes, T& value) {
  SerializedPayload_t p(static_cast<uint32_t>(bytes.size()));
  std::memcpy(p.data, bytes.data(), bytes.size());
  p.length = static_cast<uint32_t>(bytes.size());
  if (!ts.deserialize(&p, &value)) fail("cannot decode a " + std::string(ts.getName()));
}

template <class T>
void write_cdr(TopicDataType& ts, T& value, const std::string& path) {
  SerializedPayload_t p(ts.getSerializedSizeProvider(&value)());
  if (!ts.serialize(&value, &p)) fail("cannot encode a " + std::string(ts.getName()));
  write_file(path, p);
}

DomainParticipant* participant() {
  int domain = 0;
  if (const char* d = std::getenv("ROS_DOMAIN_ID")) domain = std::atoi(d);
  DomainParticipantQos q = PARTICIPANT_QOS_DEFAULT;
  q.name("fastdds_peer");
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  udp->sendBufferSize = 8 * 1024 * 1024;
  udp->receiveBufferSize = 8 * 1024 * 1024;
  // Reach the unicast discovery ports of the first 32 participants on loopback.
  udp->maxInitialPeersRange = 32;
  q.transport().use_builtin_transports = false;
  q.transport().user_transports.push_back(udp);
  eprosima::fastrtps::rtps::Locator_t peer;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, "127.0.0.1");
  q.wire_protocol().builtin.initialPeersList.push_back(peer);
  q.wire_protocol().builtin.metatrafficUnicastLocatorList.push_back(peer);
  q.wire_protocol().default_unicast_locator_list.push_back(peer);
  DomainParticipant* p = DomainParticipantFactory::get_instance()->create_participant(domain, q);
  if (p == nullptr) fail("cannot create the participant");
  return p;
}

DataWriterQos writer_qos(bool reliable) {
  DataWriterQos q = DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = reliable ? RELIABLE_RELIABILITY_QOS : BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = VOLATILE_DURABILITY_QOS;
  q.history().kind = KEEP_LAST_HISTORY_QOS;
  q.history().depth = 10;
  q.publish_mode().kind = ASYNCHRONOUS_PUBLISH_MODE;
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_RESERVE_MEMORY_MODE;
  return q;
}

DataReaderQos reader_qos(bool reliable) {
  DataReaderQos q = DATAREADER_QOS_DEFAULT;
  q.reliability().kind = reliable ? RELIABLE_RELIABILITY_QOS : BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = VOLATILE_DURABILITY_QOS;
  q.history().kind = KEEP_LAST_HISTORY_QOS;
  q.history().depth = 10;
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_RESERVE_MEMORY_MODE;
  return q;
}

struct Node {
  DomainParticipant* dp = participant();
  Publisher* pub = dp->create_publisher(PUBLISHER_QOS_DEFAULT);
  Subscriber* sub = dp->create_subscriber(SUBSCRIBER_QOS_DEFAULT);

  Topic* topic(const std::string& name, TopicDataType* type) {
    TypeSupport ts(type);
    if (ts.register_type(dp) != ReturnCode_t::RETCODE_OK) fail("cannot register " + ts.get_type_name());
    Topic* t = dp->create_topic(name, ts.get_type_name(), TOPIC_QOS_DEFAULT);
    if (t == nullptr) fail("cannot create the topic " + name);
    return t;
  }
  DataWriter* writer(Topic* t, bool reliable) {
    DataWriter* w = pub->create_datawriter(t, writer_qos(reliable));
    if (w == nullptr) fail("cannot create a writer on " + t->get_name());
    return w;
  }
  DataReader* reader(Topic* t, bool reliable) {
    DataReader* r = sub->create_datareader(t, reader_qos(reliable));
    if (r == nullptr) fail("cannot create a reader on " + t->get_name());
    return r;
  }
};

bool before(Clock::time_point deadline) { return Clock::now() < deadline; }

void wait_matched(DataWriter* w, DataReader* r, Clock::time_point deadline, const std::string& what) {
  while (before(deadline)) {
    PublicationMatchedStatus ps;
    SubscriptionMatchedStatus ss;
    bool w_ok = w == nullptr || (w->get_publication_matched_status(ps) == ReturnCode_t::RETCODE_OK &&
                                 ps.current_count > 0);
    bool r_ok = r == nullptr || (r->get_subscription_matched_status(ss) == ReturnCode_t::RETCODE_OK &&
                                 ss.current_count > 0);
    if (w_ok && r_ok) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  fail("no match for " + what + " in time");
}

// Takes the next valid sample into `value`, waiting until `deadline`.
template <class T>
bool take(DataReader* r, T& value, SampleInfo& info, Clock::time_point deadline) {
  while (before(deadline)) {
    if (r->take_next_sample(&value, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) return true;
      continue;
    }
    r->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 50000000));
  }
  return false;
}

// A service client as rmw_fastrtps makes one: a request writer, a reply reader, and replies
// matched to requests by the related sample identity.
template <class Req, class Resp>
struct ServiceClient {
  DataWriter* w;
  DataReader* r;
  TopicDataType* req_type;
  TopicDataType* resp_type;

  ServiceClient(Node& n, const std::string& service, TopicDataType* rq, TopicDataType* rs)
      : req_type(rq), resp_type(rs) {
    w = n.writer(n.topic("rq" + service + "Request", rq), true);
    r = n.reader(n.topic("rr" + service + "Reply", rs), true);
  }

  // Sends `req` and waits for its reply. With `resend`, an idempotent request is sent again
  // every 5 s until one copy is answered: discovery is asymmetric, and a reply the server sends
  // before it has matched our reply reader is lost (rclcpp and rclpy clients retry the same way).
  Resp call(Req& req, Clock::time_point deadline, const std::string& what, bool resend) {
    wait_matched(w, r, deadline, what);
    std::vector<eprosima::fastrtps::rtps::SampleIdentity> sent;
    Resp resp;
    SampleInfo info;
    while (before(deadline)) {
      WriteParams wp;
      if (!w->write(&req, wp)) fail("cannot send the request to " + what);
      sent.push_back(wp.sample_identity());
      const auto next = resend ? std::min(deadline, Clock::now() + std::chrono::seconds(5)) : deadline;
      while (take(r, resp, info, next)) {
        for (const auto& id : sent) {
          if (info.related_sample_identity == id) return resp;
        }
      }
      if (!resend) break;
    }
    fail("no reply from " + what + " in time");
  }
};

int cloud_in(const std::string& topic, const std::string& out) {
  Node n;
  auto* type = new sensor_msgs::msg::PointCloud2PubSubType();
  DataReader* r = n.reader(n.topic("rt" + topic, type), false);
  sensor_msgs::msg::PointCloud2 m;
  SampleInfo info;
  if (!take(r, m, info, Clock::now() + std::chrono::seconds(60))) fail("no PointCloud2 on " + topic);
  write_cdr(*type, m, out);
  std::cout << "took a PointCloud2 of " << m.data().size() << " bytes on " << topic << std::endl;
  return 0;
}

int cloud_out(const std::string& topic, const std::string& in, double seconds) {
  Node n;
  auto* type = new sensor_msgs::msg::PointCloud2PubSubType();
  sensor_msgs::msg::PointCloud2 m;
  from_cdr(*type, read_file(in), m);
  DataWriter* w = n.writer(n.topic("rt" + topic, type), false);
  wait_matched(w, nullptr, Clock::now() + std::chrono::seconds(60), "the cloud's subscriber");
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  int sent = 0;
  while (before(end)) {
    if (!w->write(&m)) fail("cannot publish on " + topic);
    ++sent;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::cout << "published " << sent << " PointCloud2 of " << m.data().size() << " bytes on " << topic
            << std::endl;
  return 0;
}

template <class Req, class ReqT, class Resp, class RespT>
int call(const std::string& service, const std::string& in, const std::string& out) {
  Node n;
  auto* rq = new ReqT();
  auto* rs = new RespT();
  Req req;
  from_cdr(*rq, read_file(in), req);
  ServiceClient<Req, Resp> c(n, service, rq, rs);
  Resp resp = c.call(req, Clock::now() + std::chrono::seconds(120), service, true);
  write_cdr(*rs, resp, out);
  std::cout << "a reply from " << service << std::endl;
  return 0;
}

int execute(const std::string& action, const std::string& in, const std::string& out_dir) {
  using namespace lfd_msgs::action;
  Node n;
  auto* goal_type = new ExecuteTask_GoalPubSubType();
  ExecuteTask_SendGoal_Request send;
  from_cdr(*goal_type, read_file(in), send.goal());
  std::mt19937 rng(20261221);
  for (auto& b : send.goal_id().uuid()) b = static_cast<uint8_t>(rng());

  auto* fb_type = new ExecuteTask_FeedbackMessagePubSubType();
  DataReader* feedback = n.reader(n.topic("rt" + action + "/_action/feedback", fb_type), true);
  ServiceClient<ExecuteTask_SendGoal_Request, ExecuteTask_SendGoal_Response> send_goal(
      n, action + "/_action/send_goal", new ExecuteTask_SendGoal_RequestPubSubType(),
      new ExecuteTask_SendGoal_ResponsePubSubType());
  ServiceClient<ExecuteTask_GetResult_Request, ExecuteTask_GetResult_Response> get_result(
      n, action + "/_action/get_result", new ExecuteTask_GetResult_RequestPubSubType(),
      new ExecuteTask_GetResult_ResponsePubSubType());
  const auto deadline = Clock::now() + std::chrono::seconds(400);
  wait_matched(nullptr, feedback, deadline, "the action's feedback");
  // A goal is sent once (sending it again would be a second goal); rclcpp does the same.
  auto accepted = send_goal.call(send, deadline, action + " send_goal", false);
  if (!accepted.accepted()) fail("the goal was not accepted");
  std::cout << "goal accepted" << std::endl;

  // The result request waits at the server until the goal ends; the feedback is read beside.
  ExecuteTask_GetResult_Request ask;
  ask.goal_id() = send.goal_id();
  wait_matched(get_result.w, get_result.r, deadline, action + " get_result");
  WriteParams wp;
  if (!get_result.w->write(&ask, wp)) fail("cannot ask for the result");
  const auto id = wp.sample_identity();
  int k = 0;
  while (before(deadline)) {
    ExecuteTask_FeedbackMessage fb;
    SampleInfo info;
    while (feedback->take_next_sample(&fb, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data && fb.goal_id().uuid() == send.goal_id().uuid()) {
        write_cdr(*fb_type, fb, out_dir + "/feedback-" + std::to_string(k++) + ".cdr");
      }
    }
    ExecuteTask_GetResult_Response res;
    if (get_result.r->take_next_sample(&res, &info) == ReturnCode_t::RETCODE_OK && info.valid_data &&
        info.related_sample_identity == id) {
      write_cdr(*get_result.resp_type, res, out_dir + "/result.cdr");
      std::cout << "result: status " << int(res.status()) << ", " << k << " feedback messages" << std::endl;
      return 0;
    }
    get_result.r->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 20000000));
  }
  fail("no result in time");
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> a(argv + 1, argv + argc);
  if (a.size() == 3 && a[0] == "cloud-in") return cloud_in(a[1], a[2]);
  if (a.size() == 4 && a[0] == "cloud-out") return cloud_out(a[1], a[2], std::atof(a[3].c_str()));
  if (a.size() == 5 && a[0] == "call" && a[2] == "RegisterClouds") {
    using namespace lfd_msgs::srv;
    return call<RegisterClouds_Request, RegisterClouds_RequestPubSubType, RegisterClouds_Response,
                RegisterClouds_ResponsePubSubType>(a[1], a[3], a[4]);
  }
  if (a.size() == 5 && a[0] == "call" && a[2] == "GetDemo") {
    using namespace lfd_msgs::srv;
    return call<GetDemo_Request, GetDemo_RequestPubSubType, GetDemo_Response, GetDemo_ResponsePubSubType>(
        a[1], a[3], a[4]);
  }
  if (a.size() == 4 && a[0] == "execute") return execute(a[1], a[2], a[3]);
  std::cerr << "usage: fastdds_peer cloud-in TOPIC OUT.cdr | cloud-out TOPIC IN.cdr SECONDS |\n"
               "       call SERVICE RegisterClouds|GetDemo IN.cdr OUT.cdr | execute ACTION GOAL.cdr OUT_DIR\n";
  return 2;
}
