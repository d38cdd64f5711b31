// A ROS 2 peer on eProsima Fast DDS 2.9, the DDS under rmw_fastrtps (the
// default middleware of Humble and Jazzy), with the ROS 2 topic and type
// names. Built by bringup/fastdds-peer.sh from ros_msgs.idl (fastddsgen).
//
//   fastdds_peer listen N SECONDS EXPECT
//     reads rt/uav1..N/cmd (reliable, keep-all) for SECONDS, or until every
//     UAV's EXPECT commands are in; says `matched` on stderr once a writer
//     is matched on every cmd topic; prints, as JSON, the commands per UAV
//     and the type names discovery showed on rt/clock (its writers and
//     readers, from every participant).
//   fastdds_peer fleet N EPOCHS reliable|best_effort
//     plays a fleet of N UAVs: for each epoch publishes every UAV's pose,
//     battery and altitude (stamped epoch * 10 s) with that reliability,
//     and waits (at most 10 s) for the epoch's command of every UAV; prints
//     the commands per UAV per epoch as JSON.
//
// The domain is ROS_DOMAIN_ID (default 0).

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "ros_msgs.h"
#include "ros_msgsPubSubTypes.h"

using namespace eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

namespace {

// The type names seen on rt/clock, from discovery.
class Graph : public DomainParticipantListener {
 public:
  std::mutex mu;
  std::set<std::string> clock_types;

  void on_subscriber_discovery(DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    note(info.info.topicName().to_string(), info.info.typeName().to_string());
  }
  void on_publisher_discovery(DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    note(info.info.topicName().to_string(), info.info.typeName().to_string());
  }

 private:
  void note(const std::string& topic, const std::string& type) {
    if (topic == "rt/clock") {
      std::lock_guard<std::mutex> g(mu);
      clock_types.insert(type);
    }
  }
};

int domain() {
  const char* d = std::getenv("ROS_DOMAIN_ID");
  return d && *d ? std::atoi(d) : 0;
}

std::string uav(int k) { return "uav" + std::to_string(k + 1); }

// Every command reader of the fleet, reliable and keep-all.
struct Commands {
  std::vector<DataReader*> readers;
  Commands(DomainParticipant* p, Subscriber* sub, int n) {
    TypeSupport t(new uavreg_msgs::msg::dds_::MoveCommand_PubSubType());
    t.register_type(p);
    DataReaderQos q = DATAREADER_QOS_DEFAULT;
    q.reliability().kind = RELIABLE_RELIABILITY_QOS;
    q.durability().kind = VOLATILE_DURABILITY_QOS;
    q.history().kind = KEEP_ALL_HISTORY_QOS;
    for (int k = 0; k < n; ++k) {
      Topic* topic = p->create_topic("rt/" + uav(k) + "/cmd", t.get_type_name(), TOPIC_QOS_DEFAULT);
      readers.push_back(sub->create_datareader(topic, q));
    }
  }
  // Takes what arrived: (uav, epoch) pairs.
  std::vector<std::pair<int, uint32_t>> take() {
    std::vector<std::pair<int, uint32_t>> got;
    for (size_t k = 0; k < readers.size(); ++k) {
      uavreg_msgs::msg::dds_::MoveCommand_ m;
      SampleInfo info;
      while (readers[k]->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
        if (info.valid_data) got.emplace_back(static_cast<int>(k), m.epoch());
      }
    }
    return got;
  }
};

int listen(int n, double seconds, int expect) {
  Graph graph;
  DomainParticipant* p = DomainParticipantFactory::get_instance()->create_participant(
      domain(), PARTICIPANT_QOS_DEFAULT, &graph, StatusMask::none());
  Subscriber* sub = p->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
  Commands cmds(p, sub, n);
  std::vector<int> count(n, 0);
  auto t0 = Clock::now();
  auto end = t0 + std::chrono::duration<double>(seconds);
  bool matched = false;
  while (Clock::now() < end) {
    for (auto& c : cmds.take()) count[c.first]++;
    if (!matched) {
      matched = true;
      for (auto* r : cmds.readers) {
        SubscriptionMatchedStatus ss;
        r->get_subscription_matched_status(ss);
        matched = matched && ss.current_count > 0;
      }
      if (matched) {
        std::fprintf(stderr, "matched after %.2f s\n",
                     std::chrono::duration<double>(Clock::now() - t0).count());
      }
    }
    bool all = true;
    for (int c : count) all = all && c >= expect;
    if (all) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::printf("{\"commands\": [");
  for (int k = 0; k < n; ++k) std::printf("%s%d", k ? ", " : "", count[k]);
  std::printf("], \"clock_types\": [");
  {
    std::lock_guard<std::mutex> g(graph.mu);
    bool first = true;
    for (auto& t : graph.clock_types) {
      std::printf("%s\"%s\"", first ? "" : ", ", t.c_str());
      first = false;
    }
  }
  std::printf("]}\n");
  p->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(p);
  return 0;
}

DataWriter* writer(DomainParticipant* p, Publisher* pub, TypeSupport t, const std::string& name,
                   bool reliable) {
  t.register_type(p);
  Topic* topic = p->find_topic(name, {0, 0});
  if (!topic) topic = p->create_topic(name, t.get_type_name(), TOPIC_QOS_DEFAULT);
  DataWriterQos q = DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = reliable ? RELIABLE_RELIABILITY_QOS : BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = VOLATILE_DURABILITY_QOS;
  q.history().kind = KEEP_LAST_HISTORY_QOS;
  q.history().depth = reliable ? 10 : 5;
  return pub->create_datawriter(topic, q);
}

std_msgs::msg::dds_::Header_ header(uint32_t epoch) {
  std_msgs::msg::dds_::Header_ h;
  h.stamp().sec(static_cast<int32_t>(epoch * 10));
  h.stamp().nanosec(0);
  h.frame_id("map");
  return h;
}

int fleet(int n, int epochs, bool reliable) {
  DomainParticipant* p = DomainParticipantFactory::get_instance()->create_participant(
      domain(), PARTICIPANT_QOS_DEFAULT);
  Publisher* pub = p->create_publisher(PUBLISHER_QOS_DEFAULT);
  Subscriber* sub = p->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
  Commands cmds(p, sub, n);
  std::vector<DataWriter*> poses, batteries, altitudes;
  for (int k = 0; k < n; ++k) {
    poses.push_back(writer(
        p, pub, TypeSupport(new geometry_msgs::msg::dds_::PoseStamped_PubSubType()),
        "rt/" + uav(k) + "/pose", reliable));
    batteries.push_back(writer(
        p, pub, TypeSupport(new sensor_msgs::msg::dds_::BatteryState_PubSubType()),
        "rt/" + uav(k) + "/battery", reliable));
    altitudes.push_back(writer(
        p, pub, TypeSupport(new std_msgs::msg::dds_::Float64_PubSubType()),
        "rt/" + uav(k) + "/altitude", reliable));
  }
  // Wait until ground_control reads every state topic and writes every
  // command topic.
  auto ready = [&]() {
    for (int k = 0; k < n; ++k) {
      PublicationMatchedStatus ps;
      SubscriptionMatchedStatus ss;
      for (auto* w : {poses[k], batteries[k], altitudes[k]}) {
        w->get_publication_matched_status(ps);
        if (ps.current_count == 0) return false;
      }
      cmds.readers[k]->get_subscription_matched_status(ss);
      if (ss.current_count == 0) return false;
    }
    return true;
  };
  auto t0 = Clock::now();
  while (!ready() && Clock::now() - t0 < std::chrono::seconds(20))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const double xs[] = {200, 500, 700, 300, 800, 400, 600, 100};
  const double ys[] = {300, 500, 200, 700, 800, 400, 600, 100};
  std::vector<std::vector<int>> got(epochs, std::vector<int>(n, 0));
  for (int e = 0; e < epochs; ++e) {
    for (int k = 0; k < n; ++k) {
      geometry_msgs::msg::dds_::PoseStamped_ pose;
      pose.header(header(e));
      pose.pose().position().x(xs[k % 8]);
      pose.pose().position().y(ys[k % 8]);
      pose.pose().position().z(300.0);
      pose.pose().orientation().w(1.0);
      poses[k]->write(&pose);
      sensor_msgs::msg::dds_::BatteryState_ b;
      b.header(header(e));
      const float nan = std::numeric_limits<float>::quiet_NaN();
      b.voltage(nan); b.temperature(nan); b.current(nan); b.charge(nan);
      b.capacity(nan); b.design_capacity(nan);
      b.percentage(1.0f);
      b.present(true);
      batteries[k]->write(&b);
      std_msgs::msg::dds_::Float64_ a;
      a.data(300.0);
      altitudes[k]->write(&a);
    }
    auto deadline = Clock::now() + std::chrono::seconds(10);
    int have = 0;
    while (have < n && Clock::now() < deadline) {
      for (auto& c : cmds.take()) {
        if (c.second < static_cast<uint32_t>(epochs)) {
          if (c.second == static_cast<uint32_t>(e) && got[e][c.first] == 0) have++;
          got[c.second][c.first]++;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  std::printf("{\"commands\": [");
  for (int e = 0; e < epochs; ++e) {
    std::printf("%s[", e ? ", " : "");
    for (int k = 0; k < n; ++k) std::printf("%s%d", k ? ", " : "", got[e][k]);
    std::printf("]");
  }
  std::printf("]}\n");
  p->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(p);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "listen" && argc == 5)
    return listen(std::atoi(argv[2]), std::atof(argv[3]), std::atoi(argv[4]));
  if (mode == "fleet" && argc == 5)
    return fleet(std::atoi(argv[2]), std::atoi(argv[3]), std::string(argv[4]) == "reliable");
  std::fprintf(stderr,
               "usage: fastdds_peer listen N SECONDS EXPECT | fastdds_peer fleet N EPOCHS "
               "reliable|best_effort\n");
  return 2;
}
