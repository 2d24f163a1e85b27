// Tests of the Xsens MVN datagram decoder and sample assembler on byte streams built from the
// published layout: the header bytes at their offsets, every decoded pose equal to what was
// encoded, multi-datagram samples, and corrupted, truncated, reordered and duplicated datagrams.
#include "mocapseg/drivers/mvn_protocol.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <vector>

namespace mocapseg::drivers::mvn {
namespace {

std::vector<PoseItem> test_items(int n) {
  std::vector<PoseItem> items;
  for (int i = 0; i < n; ++i) {
    const float a = 0.1f * static_cast<float>(i);
    const float c = std::cos(a / 2), s = std::sin(a / 2);
    items.push_back({i + 1, {a, -a, 2 * a}, {c, 0, s, 0}});
  }
  return items;
}

Header test_header(std::uint32_t sample) {
  Header h;
  h.sample = sample;
  h.time_code = 1000 + sample;
  h.body_segments = 23;
  return h;
}

std::unique_ptr<Datagram> decoded(const std::vector<std::uint8_t>& bytes) {
  auto out = std::make_unique<Datagram>();
  EXPECT_EQ(decode_datagram(bytes, *out), Rejection::none);
  return out;
}

TEST(MvnProtocol, HeaderFieldsSitAtThePublishedOffsets) {
  const auto datagrams = encode_sample(test_header(0x01020304), test_items(23), 255);
  ASSERT_EQ(datagrams.size(), 1u);
  const auto& d = datagrams[0];
  ASSERT_EQ(d.size(), 24u + 23u * 32u);  // 760 bytes: what MVN sends for 23 segments
  EXPECT_EQ(std::string(d.begin(), d.begin() + 6), "MXTP02");
  EXPECT_EQ(d[6], 0x01);  // sample counter, big-endian
  EXPECT_EQ(d[9], 0x04);
  EXPECT_EQ(d[10], 0x80);                  // datagram 0, the last of its sample
  EXPECT_EQ(d[11], 23);                    // items
  EXPECT_EQ(d[17], 23);                    // body segments
  EXPECT_EQ(d[22] << 8 | d[23], 23 * 32);  // payload size
  EXPECT_EQ(d[27], 1);                     // first item's segment id, big-endian
  // position x of segment 1 is 0.0f; its quaternion re is cos(0) = 1.0f = 0x3f800000.
  EXPECT_EQ(d[40], 0x3f);
  EXPECT_EQ(d[41], 0x80);
}

TEST(MvnProtocol, EveryDecodedPoseEqualsWhatWasEncoded) {
  const auto items = test_items(23);
  const auto datagrams = encode_sample(test_header(7), items, 255);
  const auto out = decoded(datagrams[0]);
  EXPECT_EQ(out->header.sample, 7u);
  EXPECT_EQ(out->header.time_code, 1007u);
  EXPECT_TRUE(out->header.last);
  ASSERT_EQ(out->header.items, 23);
  for (std::size_t i = 0; i < items.size(); ++i) {
    EXPECT_EQ(out->items[i].segment, items[i].segment);
    EXPECT_EQ(out->items[i].position, items[i].position);
    EXPECT_EQ(out->items[i].orientation, items[i].orientation);
  }
}

TEST(MvnProtocol, RejectsCorruptedAndTruncatedDatagrams) {
  const auto good = encode_sample(test_header(1), test_items(4), 255)[0];
  Datagram out;
  for (std::size_t n = 0; n < good.size(); ++n) {
    const std::vector<std::uint8_t> cut(good.begin(), good.begin() + static_cast<long>(n));
    EXPECT_NE(decode_datagram(cut, out), Rejection::none) << "truncated to " << n;
  }
  auto bad = good;
  bad[0] = 'N';
  EXPECT_EQ(decode_datagram(bad, out), Rejection::not_mxtp);
  bad = good;
  bad[5] = '1';  // type 01: Euler poses
  EXPECT_EQ(decode_datagram(bad, out), Rejection::unsupported_type);
  bad = good;
  bad[11] = 5;  // item count disagrees with the payload size
  EXPECT_EQ(decode_datagram(bad, out), Rejection::size_mismatch);
  bad = good;
  bad.push_back(0);
  EXPECT_EQ(decode_datagram(bad, out), Rejection::size_mismatch);
  auto nan_items = test_items(4);
  nan_items[2].orientation[1] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(decode_datagram(encode_sample(test_header(1), nan_items, 255)[0], out),
            Rejection::bad_orientation);
  auto zero_items = test_items(4);
  zero_items[0].orientation = {0, 0, 0, 0};
  EXPECT_EQ(decode_datagram(encode_sample(test_header(1), zero_items, 255)[0], out),
            Rejection::bad_orientation);
}

// A datagram passed every format check and still could hold no pose: items with ids -1, 0 or
// 2^31-1, or 23 items all for segment 1, became frames. A sample is one pose of each segment,
// and MVN numbers its segments from 1.
TEST(MvnProtocol, SegmentIdsOutsideTheRangeOrGivenTwiceAreNamed) {
  auto items = test_items(23);
  EXPECT_EQ(segment_id_problem(items, kMaxMvnSegmentId), "");
  EXPECT_EQ(segment_id_problem({}, kMaxMvnSegmentId), "") << "what is missing is the mapping's";
  for (const std::int32_t id : {-1, 0, 68, 99999, std::numeric_limits<std::int32_t>::max()}) {
    items[4].segment = id;
    EXPECT_EQ(segment_id_problem(items, kMaxMvnSegmentId),
              "segment id " + std::to_string(id) + " outside 1..67");
  }
  for (PoseItem& item : items) item.segment = 1;
  EXPECT_EQ(segment_id_problem(items, kMaxMvnSegmentId), "segment 1 given twice");
  EXPECT_EQ(segment_id_problem(test_items(31), 31), "") << "the skeleton mapping: one per bone";
  EXPECT_EQ(segment_id_problem(test_items(31), 30), "segment id 31 outside 1..30");
}

TEST(MvnAssembler, PutsAMultiDatagramSampleTogetherInAnyOrder) {
  const auto items = test_items(31);
  auto datagrams = encode_sample(test_header(5), items, 8);
  ASSERT_EQ(datagrams.size(), 4u);
  SampleAssembler assembler;
  const int order[] = {2, 0, 3, 1};
  for (int k = 0; k < 4; ++k) {
    const auto outcome = assembler.add(*decoded(datagrams[static_cast<std::size_t>(order[k])]));
    EXPECT_EQ(outcome,
              k < 3 ? SampleAssembler::Outcome::partial : SampleAssembler::Outcome::complete);
  }
  ASSERT_EQ(assembler.items().size(), items.size());
  std::vector<bool> seen(items.size() + 1, false);
  for (const PoseItem& item : assembler.items()) {
    const auto& original = items[static_cast<std::size_t>(item.segment - 1)];
    EXPECT_EQ(item.orientation, original.orientation);
    EXPECT_EQ(item.position, original.position);
    seen[static_cast<std::size_t>(item.segment)] = true;
  }
  EXPECT_EQ(std::count(seen.begin() + 1, seen.end(), true), 31);
  EXPECT_EQ(assembler.lost() + assembler.late() + assembler.duplicates(), 0);
}

TEST(MvnAssembler, CountsLostLateAndDuplicateSamples) {
  SampleAssembler assembler;
  const auto add = [&](std::uint32_t sample, std::size_t datagram = 0) {
    return assembler.add(
        *decoded(encode_sample(test_header(sample), test_items(20), 10)[datagram]));
  };
  using Outcome = SampleAssembler::Outcome;
  EXPECT_EQ(add(10, 0), Outcome::partial);
  EXPECT_EQ(add(10, 0), Outcome::duplicate);
  EXPECT_EQ(add(10, 1), Outcome::complete);
  EXPECT_EQ(add(10, 1), Outcome::duplicate);
  EXPECT_EQ(add(11, 1), Outcome::partial);
  EXPECT_EQ(add(13, 0), Outcome::partial);  // abandons 11, half received
  EXPECT_EQ(add(11, 0), Outcome::late);
  EXPECT_EQ(add(13, 1), Outcome::complete);
  EXPECT_EQ(assembler.lost(), 2);  // 11 and 12
  EXPECT_EQ(add(12, 0), Outcome::late);
  EXPECT_EQ(assembler.late(), 2);
  EXPECT_EQ(assembler.duplicates(), 2);
  EXPECT_EQ(assembler.incomplete(), 1);  // 11, which 13 abandoned
}

// Samples whose last datagram never came made no frame and no count: a run of them ended with
// "0 frames, 0 rejected" and nothing else. They are counted as incomplete.
TEST(MvnAssembler, CountsSamplesWhoseDatagramsNeverAllCame) {
  SampleAssembler assembler;
  for (std::uint32_t sample = 0; sample < 10; ++sample) {
    const auto first_half = encode_sample(test_header(sample), test_items(20), 10)[0];
    EXPECT_EQ(assembler.add(*decoded(first_half)), SampleAssembler::Outcome::partial);
  }
  EXPECT_EQ(assembler.incomplete(), 10);  // nine abandoned, one still being put together
  EXPECT_EQ(assembler.lost(), 0);
  for (const auto& datagram : encode_sample(test_header(10), test_items(20), 10))
    (void)assembler.add(*decoded(datagram));
  EXPECT_EQ(assembler.incomplete(), 10);
}

// A sample counter that jumped to 2^31 was taken for 2^31 lost samples ("2147483649 dropped").
// A jump further than an hour of samples is a restarted or corrupt count, as one far back is.
TEST(MvnAssembler, ACounterJumpBeyondAnHourOfSamplesIsARestartNotLoss) {
  SampleAssembler assembler;
  const auto add = [&](std::uint32_t sample, std::size_t datagram = 0) {
    return assembler.add(
        *decoded(encode_sample(test_header(sample), test_items(20), 10)[datagram]));
  };
  const auto complete = [&](std::uint32_t sample) {
    return add(sample, 0) == SampleAssembler::Outcome::partial &&
           add(sample, 1) == SampleAssembler::Outcome::complete;
  };
  EXPECT_TRUE(complete(0));
  EXPECT_TRUE(complete(5));
  EXPECT_EQ(assembler.lost(), 4);
  EXPECT_TRUE(complete(240 * 3600 + 5));  // an hour at 240 Hz: still a gap
  EXPECT_EQ(assembler.lost(), 4 + 240 * 3600 - 1);
  SampleAssembler restarted;
  const auto restarted_complete = [&](std::uint32_t sample) {
    return restarted.add(*decoded(encode_sample(test_header(sample), test_items(3), 255)[0])) ==
           SampleAssembler::Outcome::complete;
  };
  EXPECT_TRUE(restarted_complete(5));
  EXPECT_TRUE(restarted_complete(0x80000000u));
  EXPECT_TRUE(restarted_complete(6));  // the old count again: a restart, not a straggler
  EXPECT_TRUE(restarted_complete(7));
  EXPECT_EQ(restarted.lost(), 0);
  EXPECT_EQ(restarted.late(), 0);
  // Half a sample far ahead does not make the count it left late forever.
  EXPECT_EQ(add(0x80000000u + 100, 0), SampleAssembler::Outcome::partial);
  EXPECT_TRUE(complete(240 * 3600 + 6));
}

TEST(MvnAssembler, FollowsTheSampleCounterAcrossItsWrapAndARestart) {
  SampleAssembler assembler;
  const auto complete = [&](std::uint32_t sample) {
    return assembler.add(*decoded(encode_sample(test_header(sample), test_items(3), 255)[0])) ==
           SampleAssembler::Outcome::complete;
  };
  EXPECT_TRUE(complete(0xffffffffu));
  EXPECT_TRUE(complete(0));  // wrapped: the next sample, none lost
  EXPECT_EQ(assembler.lost(), 0);
  EXPECT_TRUE(complete(5000));
  EXPECT_TRUE(complete(1));  // MVN restarted its counter: a new stream, not a straggler
  EXPECT_EQ(assembler.late(), 0);
}

}  // namespace
}  // namespace mocapseg::drivers::mvn
