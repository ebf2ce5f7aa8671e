// tests/test_mcap.cpp — the MCAP container Periscope writes (core/src/mcap/): record bytes,
// CRCs, index offsets read back from the summary, a run's streams round-tripped through the
// reader, files cut at random points (a killed run), hostile bytes, repair, ENOSPC and EFBIG.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zstd.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <random>

#include "core/clock.h"
#include "core/src/csv_sink.h"
#include "core/src/mcap/byte_cursor.h"
#include "core/src/mcap/crc32.h"
#include "core/src/mcap/mcap_parts.h"
#include "core/src/mcap/mcap_reader.h"
#include "core/src/mcap/mcap_records.h"
#include "core/src/mcap/mcap_writer.h"
#include "core/telemetry.h"
#include "core/telemetry_config.h"
#include "core/telemetry_log.h"
#include "test_support.h"
#include "tracking/pose_log.h"

namespace periscope::core::mcap {
namespace {

std::vector<std::uint8_t> readAll(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeAll(const std::filesystem::path& p, std::span<const std::uint8_t> bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

std::uint64_t le64(std::span<const std::uint8_t> b, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i)
    v |= static_cast<std::uint64_t>(b[at + static_cast<std::size_t>(i)]) << (8 * i);
  return v;
}

TEST(McapRecords, HeaderBytesAreAsSpecified) {
  Bytes out;
  appendHeader(out, "", "ab");
  const Bytes expected{0x01, 10, 0, 0, 0,   0,  0, 0, 0,  // opcode, content length 4 + 0 + 4 + 2
                       0,    0,  0, 0,                    // profile ""
                       2,    0,  0, 0, 'a', 'b'};
  EXPECT_EQ(out, expected);
}

TEST(McapRecords, Crc32IsTheIsoHdlcCheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32(0, std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size())),
            0xCBF43926u);
  // Incremental equals whole.
  const auto* b = reinterpret_cast<const std::uint8_t*>(s.data());
  EXPECT_EQ(crc32(crc32(0, std::span(b, 4)), std::span(b + 4, 5)), 0xCBF43926u);
}

// A file of `chunks` chunks of `per_chunk` messages each on two channels.
std::filesystem::path writeSample(const std::string& name, int chunks, int per_chunk) {
  const auto path = test::tempFile(name + ".mcap");
  auto w = McapWriter::create(path);
  EXPECT_TRUE(w.ok());
  EXPECT_TRUE((*w)->addSchema({1, "s", "", {}}).ok());
  EXPECT_TRUE((*w)->addChannel({1, 1, "/a", "raw", {}}).ok());
  EXPECT_TRUE((*w)->addChannel({2, 1, "/b", "raw", {{"k", "v"}}}).ok());
  std::uint64_t t = 1000;
  for (int c = 0; c < chunks; ++c) {
    for (int i = 0; i < per_chunk; ++i, t += 10) {
      const std::uint8_t data[3] = {static_cast<std::uint8_t>(c), static_cast<std::uint8_t>(i), 7};
      EXPECT_TRUE((*w)->addMessage(static_cast<std::uint16_t>(1 + i % 2), t, t, data).ok());
    }
    EXPECT_TRUE((*w)->closeChunk().ok());
  }
  EXPECT_TRUE((*w)->addMetadata("m", {{"x", "1"}}).ok());
  EXPECT_TRUE((*w)->finish().ok());
  return path;
}

// Follows the footer to the summary and checks every chunk index, message index and CRC in it
// against the bytes they point at.
TEST(McapWriter, SummaryOffsetsAndCrcsPointAtTheirRecords) {
  const auto path = writeSample("summary", 3, 10);
  const auto f = readAll(path);
  ASSERT_GT(f.size(), 8u + 9 + 20 + 8);
  ASSERT_TRUE(std::equal(kMagic, kMagic + 8, f.end() - 8));
  const std::size_t footer = f.size() - 8 - kRecordPrefixBytes - kFooterContentBytes;
  ASSERT_EQ(f[footer], static_cast<std::uint8_t>(Opcode::kFooter));
  const std::uint64_t summary_start = le64(f, footer + 9), offsets_start = le64(f, footer + 17);
  std::uint32_t summary_crc = 0;
  ByteCursor(std::span(f).subspan(footer + 25, 4)).u32(summary_crc);
  EXPECT_EQ(crc32(0, std::span(f).subspan(summary_start, footer + 25 - summary_start)),
            summary_crc);
  // Data End holds the CRC of everything before it.
  const std::size_t data_end = summary_start - kRecordPrefixBytes - 4;
  ASSERT_EQ(f[data_end], static_cast<std::uint8_t>(Opcode::kDataEnd));
  std::uint32_t data_crc = 0;
  ByteCursor(std::span(f).subspan(data_end + 9, 4)).u32(data_crc);
  EXPECT_EQ(crc32(0, std::span(f).subspan(0, data_end)), data_crc);

  int chunk_indexes = 0, offsets = 0;
  for (std::size_t at = summary_start; at < offsets_start;) {
    const std::uint64_t len = le64(f, at + 1);
    ByteCursor c{std::span(f).subspan(at + 9, len)};
    if (f[at] == static_cast<std::uint8_t>(Opcode::kChunkIndex)) {
      ++chunk_indexes;
      std::uint64_t start, end, chunk_at, chunk_len;
      std::span<const std::uint8_t> map;
      ASSERT_TRUE(c.u64(start) && c.u64(end) && c.u64(chunk_at) && c.u64(chunk_len) &&
                  c.prefixed(map));
      EXPECT_EQ(f[chunk_at], static_cast<std::uint8_t>(Opcode::kChunk));
      EXPECT_EQ(le64(f, chunk_at + 1) + 9, chunk_len);
      ByteCursor m(map);
      std::uint16_t channel;
      std::uint64_t index_at;
      while (m.left() > 0) {
        ASSERT_TRUE(m.u16(channel) && m.u64(index_at));
        EXPECT_EQ(f[index_at], static_cast<std::uint8_t>(Opcode::kMessageIndex));
        std::uint16_t indexed_channel = 0;
        ByteCursor(std::span(f).subspan(index_at + 9, 2)).u16(indexed_channel);
        EXPECT_EQ(indexed_channel, channel);
      }
    }
    at += 9 + len;
  }
  EXPECT_EQ(chunk_indexes, 3);
  for (std::size_t at = offsets_start; at < footer; at += 9 + le64(f, at + 1)) {
    ASSERT_EQ(f[at], static_cast<std::uint8_t>(Opcode::kSummaryOffset));
    const std::uint64_t group_start = le64(f, at + 10);
    EXPECT_EQ(f[group_start], f[at + 9]) << "a summary offset points at its group's first record";
    ++offsets;
  }
  EXPECT_GE(offsets, 4);  // schemas, channels, statistics, chunk indexes, metadata indexes
}

TEST(McapWriter, MessageIndexOffsetsPointAtMessagesInTheChunk) {
  const auto path = writeSample("msgindex", 1, 6);
  const auto f = readAll(path);
  auto scan = scanMcap(path, nullptr);
  ASSERT_TRUE(scan.ok());
  ASSERT_EQ(scan->chunk_indexes.size(), 1u);
  const auto& ci = scan->chunk_indexes[0];
  // Decompress the chunk and follow each index entry to a message record with that log time.
  ByteCursor c{std::span(f).subspan(ci.chunk_start_offset + 9)};
  std::uint64_t s, e, usize, rsize;
  std::uint32_t crc;
  std::string comp;
  ASSERT_TRUE(c.u64(s) && c.u64(e) && c.u64(usize) && c.u32(crc) && c.string(comp) && c.u64(rsize));
  EXPECT_EQ(comp, "zstd");
  std::vector<std::uint8_t> plain(usize);
  ASSERT_EQ(ZSTD_decompress(plain.data(), usize, c.rest().data(), rsize), usize);
  EXPECT_EQ(crc32(0, plain), crc);
  ASSERT_EQ(ci.message_index_offsets.size(), 2u);
  int entries = 0;
  for (const auto& [channel, at] : ci.message_index_offsets) {
    ByteCursor m{std::span(f).subspan(at + 9, le64(f, at + 1))};
    std::uint16_t ch;
    std::span<const std::uint8_t> arr;
    ASSERT_TRUE(m.u16(ch) && m.prefixed(arr));
    ByteCursor a(arr);
    std::uint64_t t, off;
    while (a.left() > 0 && a.u64(t) && a.u64(off)) {
      ASSERT_LT(off, plain.size());
      EXPECT_EQ(plain[off], static_cast<std::uint8_t>(Opcode::kMessage));
      EXPECT_EQ(le64(plain, off + 9 + 2 + 4), t);
      ++entries;
    }
  }
  EXPECT_EQ(entries, 6);
}

// The decompressed records of the file's first chunk.
std::vector<std::uint8_t> firstChunkRecords(const std::filesystem::path& path) {
  const auto f = readAll(path);
  auto scan = scanMcap(path, nullptr);
  EXPECT_TRUE(scan.ok() && !scan->chunk_indexes.empty());
  if (!scan.ok() || scan->chunk_indexes.empty()) return {};
  ByteCursor c{std::span(f).subspan(scan->chunk_indexes[0].chunk_start_offset + 9)};
  std::uint64_t s, e, usize, rsize;
  std::uint32_t crc;
  std::string comp;
  EXPECT_TRUE(c.u64(s) && c.u64(e) && c.u64(usize) && c.u32(crc) && c.string(comp) && c.u64(rsize));
  std::vector<std::uint8_t> plain(usize);
  EXPECT_EQ(ZSTD_decompress(plain.data(), usize, c.rest().data(), rsize), usize);
  return plain;
}

// Records of one channel sit together in a chunk (zstd finds more to share between alike
// neighbours), each channel's in the order it came, with sequence 0.
TEST(McapWriter, ChunkRecordsAreGroupedByChannel) {
  const auto path = writeSample("grouped", 1, 8);  // channels 1, 2, 1, 2, ...
  const auto plain = firstChunkRecords(path);
  std::vector<std::uint16_t> channels;
  std::vector<std::uint64_t> times;
  for (std::size_t at = 0; at + 9 <= plain.size(); at += 9 + le64(plain, at + 1)) {
    ASSERT_EQ(plain[at], static_cast<std::uint8_t>(Opcode::kMessage));
    channels.push_back(static_cast<std::uint16_t>(plain[at + 9] | (plain[at + 10] << 8)));
    EXPECT_EQ(le64(plain, at + 11) & 0xFFFFFFFFu, 0u) << "sequence";
    times.push_back(le64(plain, at + 15));
  }
  EXPECT_EQ(channels, (std::vector<std::uint16_t>{1, 1, 1, 1, 2, 2, 2, 2}));
  EXPECT_EQ(times, (std::vector<std::uint64_t>{1000, 1020, 1040, 1060, 1010, 1030, 1050, 1070}));
}

// A killed run: the file cut anywhere gives exactly the messages of the chunks before the cut.
TEST(McapReader, AFileCutAnywhereReadsUpToItsLastWholeChunk) {
  const int kChunks = 12, kPer = 20;
  const auto path = writeSample("cut", kChunks, kPer);
  const auto f = readAll(path);
  auto full = scanMcap(path, nullptr);
  ASSERT_TRUE(full.ok());
  ASSERT_TRUE(full->complete);
  ASSERT_EQ(full->message_count, static_cast<std::uint64_t>(kChunks * kPer));
  std::mt19937 rng(31);
  const auto cut_path = test::tempFile("cut_prefix.mcap");
  for (int trial = 0; trial < 60; ++trial) {
    const std::size_t cut = 8 + rng() % (f.size() - 8);
    writeAll(cut_path, std::span(f).subspan(0, cut));
    std::uint64_t expected = 0;
    for (const auto& ci : full->chunk_indexes) {
      if (ci.chunk_start_offset + ci.chunk_length <= cut) expected += kPer;
    }
    auto r = scanMcap(cut_path, nullptr);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->message_count, expected) << "cut at " << cut;
    if (cut < f.size()) {
      EXPECT_FALSE(r->problems.empty());
    }
  }
}

// Hostile files: flipped bytes and absurd lengths never crash the reader or make it allocate
// what the file claims.
TEST(McapReader, HostileBytesGiveProblemsNotCrashes) {
  const auto path = writeSample("hostile", 4, 15);
  const auto f = readAll(path);
  const auto bad = test::tempFile("hostile_mut.mcap");
  std::mt19937 rng(7);
  for (int trial = 0; trial < 300; ++trial) {
    auto g = f;
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int i = 0; i < flips; ++i)
      g[8 + rng() % (g.size() - 8)] = static_cast<std::uint8_t>(rng());
    writeAll(bad, g);
    auto r = scanMcap(bad, [](const Schema*, const Channel&, const ScannedMessage& m) {
      ASSERT_LE(m.data.size(), 1u << 20);
    });
    ASSERT_TRUE(r.ok());
    EXPECT_LE(r->message_count, 60u);
  }
  // A chunk that claims a terabyte uncompressed is skipped, not allocated.
  Bytes evil(std::begin(kMagic), std::end(kMagic));
  const std::uint8_t payload[4] = {1, 2, 3, 4};
  appendChunk(evil, 0, 0, 1ull << 40, 0, "zstd", payload);
  writeAll(bad, evil);
  auto r = scanMcap(bad, nullptr);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->message_count, 0u);
  ASSERT_FALSE(r->problems.empty());
  EXPECT_NE(r->problems[0].find("over the reader's limit"), std::string::npos) << r->problems[0];
  // A record length of 2^64-1 is past the end of any file.
  Bytes huge(std::begin(kMagic), std::end(kMagic));
  huge.push_back(0x05);
  for (int i = 0; i < 8; ++i) huge.push_back(0xFF);
  writeAll(bad, huge);
  auto h = scanMcap(bad, nullptr);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->message_count, 0u);
  // Not MCAP at all.
  writeAll(bad, std::vector<std::uint8_t>{'t', 'i', 'm', 'e', '_', 'n', 's', '\n'});
  EXPECT_FALSE(scanMcap(bad, nullptr).ok());
}

// TelemetryWriter in its default format: the rows come back as pushed, per stream and in order.
TEST(McapTelemetry, StreamsRoundTripThroughRunMcap) {
  const auto dir = test::freshTempDir("mcap_roundtrip");
  {
    auto w = TelemetryWriter::open(dir);
    ASSERT_TRUE(w.ok());
    auto head =
        (*w)->addStream("head_pose", {"time_ns", "x_mm", "y_mm", "z_mm", "qw", "qx", "qy", "qz"});
    auto generic = (*w)->addStream("burst", {"i_count", "value_ms"});
    auto empty = (*w)->addStream("audio", {"time_ns", "fill_frames"});
    ASSERT_TRUE(head.ok() && generic.ok() && empty.ok());
    for (int i = 0; i < 500; ++i) {
      ASSERT_TRUE((*head)->push({std::int64_t{1'000'000'000} + i * 2'000'000, 1.5 + i, -2.25, 1e-31,
                                 0.96705855, -0.00911132193, 0.248369194, -0.0550226063}));
      ASSERT_TRUE((*generic)->push({i, i * 0.5}));
    }
    (*w)->writeRunConfig("[run]\nseconds = 3\n");
  }
  ASSERT_TRUE(std::filesystem::exists(dir / "run.mcap"));
  auto log = readTelemetryMcap(dir / "run.mcap");
  ASSERT_TRUE(log.ok()) << log.error().message;
  EXPECT_TRUE(log->complete);
  EXPECT_TRUE(log->problems.empty()) << log->problems[0];
  EXPECT_EQ(log->run_config_toml, "[run]\nseconds = 3\n");
  ASSERT_EQ(log->tables.size(), 3u);
  const auto* head = log->table("head_pose");
  ASSERT_NE(head, nullptr);
  EXPECT_EQ(head->topic, "/head/pose");
  ASSERT_EQ(head->rows.size(), 500u);
  for (std::size_t i = 0; i < 500; ++i) {
    const auto& r = head->rows[i];
    EXPECT_EQ(r[0].i, 1'000'000'000 + static_cast<std::int64_t>(i) * 2'000'000);
    // What the CSV writer prints of the values at the recorded precision (1 um, 1e-6).
    EXPECT_EQ(formatCsvRow(r), formatCsvRow(std::vector<TelemetryValue>{
                                   r[0].i, 1.5 + static_cast<double>(i), -2.25, 0.0, 0.967059,
                                   -0.009111, 0.248369, -0.055023}));
  }
  const auto* burst = log->table("burst");
  ASSERT_NE(burst, nullptr);
  ASSERT_EQ(burst->rows.size(), 500u);
  EXPECT_EQ(burst->rows[499][0].kind, TelemetryValue::Kind::kInt);
  EXPECT_EQ(burst->rows[499][0].i, 499);
  EXPECT_EQ(burst->rows[499][1].r, 249.5);
  ASSERT_NE(log->table("audio"), nullptr);
  EXPECT_TRUE(log->table("audio")->rows.empty());
  const auto& summary = log->metadata.at("telemetry_summary");
  EXPECT_EQ(summary.at("head_pose.written_count"), "500");
  EXPECT_EQ(summary.at("burst.accepted_count"), "500");
}

std::vector<std::vector<std::string>> csvCells(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    rows.emplace_back();
    std::size_t start = 0;
    for (std::size_t comma; (comma = line.find(',', start)) != std::string::npos; start = comma + 1)
      rows.back().push_back(line.substr(start, comma - start));
    rows.back().push_back(line.substr(start));
  }
  return rows;
}

// The same header and rows; a cell the same text, or (a real column) the same number to half
// its column's recorded unit: 1 um for *_mm, 1e-6 for quaternion parts and microdegrees.
void expectSameToRecordedPrecision(const std::filesystem::path& exported,
                                   const std::filesystem::path& written) {
  const auto a = csvCells(exported), b = csvCells(written);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a[0], b[0]);
  for (std::size_t r = 1; r < a.size(); ++r) {
    ASSERT_EQ(a[r].size(), b[r].size());
    for (std::size_t c = 0; c < a[r].size(); ++c) {
      if (a[r][c] == b[r][c]) continue;
      const std::string& col = a[0][c];
      const double half_unit = col.ends_with("_mm") ? 0.5e-3 : 0.5e-6;
      EXPECT_NEAR(std::stod(a[r][c]), std::stod(b[r][c]), half_unit + 1e-12)
          << col << " row " << r << ": " << a[r][c] << " against " << b[r][c];
    }
  }
}

TEST(McapTelemetry, ExportWritesTheCsvFilesTheCsvFormatWrites) {
  const auto mdir = test::freshTempDir("mcap_export_m"), cdir = test::freshTempDir("mcap_export_c");
  for (const auto& [dir, format] :
       {std::pair{mdir, TelemetryFormat::kMcap}, {cdir, TelemetryFormat::kCsv}}) {
    TelemetryOptions o;
    o.format = format;
    auto w = TelemetryWriter::open(dir, o);
    ASSERT_TRUE(w.ok());
    auto s = (*w)->addStream("robot_state",
                             {"time_ns", "x_mm", "y_mm", "z_mm", "qw", "qx", "qy", "qz", "j1_deg",
                              "j2_deg", "j3_deg", "j4_deg", "j5_deg", "j6_deg"});
    auto c = (*w)->addStream(
        "commands", {"seq_index", "send_ns", "reply_ns", "round_trip_ms", "robot_state_code"});
    ASSERT_TRUE(s.ok() && c.ok());
    for (int i = 0; i < 300; ++i) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      ASSERT_TRUE((*s)->push({std::int64_t{2413548560113} + i * 4'000'000, 469.96954 - i * 0.01,
                              3.08148791e-31, 825.252892, 0.54167522, 0.454519478, -0.454519478,
                              -0.54167522, nan, 0.0, 1.0 / 3.0, 0.0, -80.0, -180.0}));
      ASSERT_TRUE((*c)->push({i, std::int64_t{2413556246694} + i, std::int64_t{0}, -1.0, -100}));
    }
  }
  auto log = readTelemetryMcap(mdir / "run.mcap");
  ASSERT_TRUE(log.ok());
  const auto out = test::freshTempDir("mcap_export_out");
  ASSERT_TRUE(exportTelemetryCsv(*log, out).ok());
  for (const char* f : {"commands.csv", "telemetry_summary.csv"}) {
    EXPECT_EQ(readAll(out / f), readAll(cdir / f)) << f;
  }
  expectSameToRecordedPrecision(out / "robot_state.csv", cdir / "robot_state.csv");
}

TEST(McapTelemetry, RepairGivesAKilledRunItsSummary) {
  const auto path = writeSample("repair", 5, 10);
  auto f = readAll(path);
  auto full = scanMcap(path, nullptr);
  ASSERT_TRUE(full.ok());
  // Cut in the middle of the fourth chunk: three chunks survive.
  const auto& c3 = full->chunk_indexes[3];
  f.resize(c3.chunk_start_offset + c3.chunk_length / 2);
  const auto cut = test::tempFile("repair_cut.mcap");
  writeAll(cut, f);
  auto r = repairTelemetryMcap(cut);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->was_complete);
  EXPECT_EQ(r->messages, 30u);
  auto after = scanMcap(cut, nullptr);
  ASSERT_TRUE(after.ok());
  EXPECT_TRUE(after->complete);
  EXPECT_EQ(after->message_count, 30u);
  EXPECT_TRUE(after->problems.empty());
  auto log = readTelemetryMcap(cut);
  ASSERT_TRUE(log.ok());
  EXPECT_EQ(log->metadata.at("telemetry_summary").at("recovered_by_repair"), "true");
  auto again = repairTelemetryMcap(cut);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->was_complete);
}

// A disk that is full (/dev/full answers every write with ENOSPC) when the run starts: the
// writer refuses to open, naming the file and the cause (mid-run failures: the EFBIG test).
TEST(McapTelemetry, DiskFullAtTheStartIsRefusedWithItsCause) {
  const auto dir = test::freshTempDir("mcap_enospc");
  std::filesystem::create_symlink("/dev/full", dir / "run.mcap");
  auto w = TelemetryWriter::open(dir);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.error().message.find("the disk is full (ENOSPC)"), std::string::npos)
      << w.error().message;
  EXPECT_NE(w.error().message.find("run.mcap"), std::string::npos) << w.error().message;
}

// RLIMIT_FSIZE in a child process: EFBIG (not SIGXFSZ) stops the recording, and what reached
// the file reads back up to the stop.
TEST(McapTelemetry, FileSizeLimitStopsTheRecordingAndTheFileReadsUpToIt) {
  const auto dir = test::freshTempDir("mcap_efbig");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    rlimit lim{200'000, 200'000};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    TelemetryOptions o;
    o.zstd_level = 0;  // uncompressed, so the limit is reached quickly
    auto w = TelemetryWriter::open(dir, o);
    if (!w) ::_exit(2);
    auto s = (*w)->addStream("burst", {"i_count", "value_ms"});
    if (!s) ::_exit(3);
    for (int i = 0; i < 40000; ++i) {
      (*s)->push({i, i * 0.25});
      if (i % 1000 == 999) (*w)->flush();
    }
    const std::string why = (*w)->recordingFailure();
    ::_exit(why.find("EFBIG") != std::string::npos ? 0 : 4);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "the child was killed (SIGXFSZ?)";
  EXPECT_EQ(WEXITSTATUS(status), 0);
  auto log = readTelemetryMcap(dir / "run.mcap");
  ASSERT_TRUE(log.ok());
  ASSERT_NE(log->table("burst"), nullptr);
  const auto& rows = log->table("burst")->rows;
  EXPECT_GT(rows.size(), 1000u);
  EXPECT_LT(rows.size(), 40000u);
  for (std::size_t i = 0; i < rows.size(); ++i)
    ASSERT_EQ(rows[i][0].i, static_cast<std::int64_t>(i));
}

// SIGKILL mid-run: the poses recorded up to at most 1.5 s before the kill read back (a chunk
// closes every second), without repair.
TEST(McapTelemetry, SigkillLosesAtMostTheOpenChunk) {
  const auto dir = test::freshTempDir("mcap_sigkill");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto w = TelemetryWriter::open(dir);
    if (!w) ::_exit(2);
    auto s =
        (*w)->addStream("head_pose", {"time_ns", "x_mm", "y_mm", "z_mm", "qw", "qx", "qy", "qz"});
    if (!s) ::_exit(3);
    for (int i = 0; i < 30000; ++i) {
      (*s)->push({Clock::nowNs(), 1.0 * i, 2.0, 3.0, 1.0, 0.0, 0.0, 0.0});
      Clock::sleepUntilNs(Clock::nowNs() + 2'000'000);
    }
    ::_exit(0);
  }
  ::usleep(3'500'000);
  const TimestampNs kill_ns = Clock::nowNs();
  ::kill(child, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  auto log = readTelemetryMcap(dir / "run.mcap");
  ASSERT_TRUE(log.ok()) << log.error().message;
  EXPECT_FALSE(log->complete);
  const auto* head = log->table("head_pose");
  ASSERT_NE(head, nullptr);
  ASSERT_FALSE(head->rows.empty());
  const TimestampNs last = head->rows.back()[0].i;
  EXPECT_GE(last, kill_ns - 1'500'000'000) << "lost " << (kill_ns - last) / 1e6 << " ms";
}

// Head poses as a tracker gives them: 500 Hz with jitter, smooth motion plus sensor noise.
std::vector<std::vector<TelemetryValue>> trackerPoses(int n) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<std::vector<TelemetryValue>> rows;
  std::int64_t t = 27027865482629;
  for (int i = 0; i < n; ++i) {
    t += 2'000'000 + static_cast<std::int64_t>(noise(rng) * 20'000);
    const double s = i * 0.002;
    const double yaw = 0.4 * std::sin(0.7 * s) + 0.0005 * noise(rng);
    const double pitch = 0.1 * std::sin(1.3 * s) + 0.0005 * noise(rng);
    const double w = std::cos(yaw / 2) * std::cos(pitch / 2),
                 x = std::cos(yaw / 2) * std::sin(pitch / 2),
                 y = std::sin(yaw / 2) * std::cos(pitch / 2),
                 z = -std::sin(yaw / 2) * std::sin(pitch / 2);
    rows.push_back({t, 30.0 * std::sin(0.5 * s) + 0.05 * noise(rng), -3.4 + 0.05 * noise(rng),
                    -28.0 + 10.0 * std::cos(0.3 * s) + 0.05 * noise(rng), w, x, y, z});
  }
  return rows;
}

// The bytes of run.mcap with `rows` on a stream named `stream` (a chunk a second).
std::uint64_t mcapBytesOf(const std::string& stream,
                          const std::vector<std::vector<TelemetryValue>>& rows) {
  const auto dir = test::freshTempDir("mcap_bytes_" + stream);
  {
    TelemetryOptions o;
    o.foxglove_rate_hz = 0;
    auto w = TelemetryWriter::open(dir, o);
    EXPECT_TRUE(w.ok());
    auto s = (*w)->addStream(stream, {"time_ns", "x_mm", "y_mm", "z_mm", "qw", "qx", "qy", "qz"});
    EXPECT_TRUE(s.ok());
    for (std::size_t i = 0; i < rows.size(); ++i) {
      (*s)->push(rows[i]);
      if (i % 500 == 499) (*w)->flush();
    }
  }
  return std::filesystem::file_size(dir / "run.mcap");
}

// Fixed point (micrometres, quaternion x 1e6, times relative to the log time): a tracker's
// head poses take at most 60 % of the same poses as doubles (a stream core/proto does not know
// gets doubles; /head/pose was foxglove.PoseInFrame, doubles, before) and under half their CSV
// text; they read back to the recorded precision: times exact, millimetres to 0.5 um,
// quaternions to 5e-7; NaN and infinities as they were.
TEST(McapTelemetry, HeadPosesAreFixedPointAndUnderHalfTheirCsv) {
  const auto dir = test::freshTempDir("mcap_fixed");
  const auto rows = trackerPoses(5000);
  std::uint64_t csv_bytes = 0;
  for (const auto& r : rows) csv_bytes += formatCsvRow(r).size();
  const std::uint64_t doubles_bytes = mcapBytesOf("pose_as_doubles", rows);
  {
    TelemetryOptions o;
    o.foxglove_rate_hz = 0;  // the stream alone
    auto w = TelemetryWriter::open(dir, o);
    ASSERT_TRUE(w.ok());
    auto head =
        (*w)->addStream("head_pose", {"time_ns", "x_mm", "y_mm", "z_mm", "qw", "qx", "qy", "qz"});
    auto cmd = (*w)->addStream(
        "commands", {"seq_index", "send_ns", "reply_ns", "round_trip_ms", "robot_state_code"});
    ASSERT_TRUE(head.ok() && cmd.ok());
    for (const auto& r : rows) {
      ASSERT_TRUE((*head)->push(r));
      if (head.value()->accepted() % 500 == 0) (*w)->flush();  // a chunk a second
    }
    const double inf = std::numeric_limits<double>::infinity();
    ASSERT_TRUE(
        (*cmd)->push({1, std::int64_t{27027874177094}, std::int64_t{27027874317672}, 0.140578, 1}));
    ASSERT_TRUE((*cmd)->push({2, std::int64_t{27027900115635}, std::int64_t{0},
                              std::numeric_limits<double>::quiet_NaN(), -100}));
    ASSERT_TRUE((*cmd)->push({3, std::int64_t{27027900115700}, std::int64_t{0}, inf, -100}));
  }
  const auto mcap_bytes = std::filesystem::file_size(dir / "run.mcap");
  EXPECT_LT(static_cast<double>(mcap_bytes), 0.50 * static_cast<double>(csv_bytes))
      << mcap_bytes << " bytes against " << csv_bytes << " of CSV";
  EXPECT_LT(static_cast<double>(mcap_bytes), 0.60 * static_cast<double>(doubles_bytes))
      << mcap_bytes << " bytes against " << doubles_bytes << " as doubles";
  auto log = readTelemetryMcap(dir / "run.mcap");
  ASSERT_TRUE(log.ok());
  const auto* head = log->table("head_pose");
  ASSERT_NE(head, nullptr);
  ASSERT_EQ(head->rows.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& got = head->rows[i];
    ASSERT_EQ(got[0].i, rows[i][0].i);
    for (int c = 1; c <= 3; ++c) ASSERT_NEAR(got[c].r, rows[i][c].r, 0.5e-3 + 1e-12);
    for (int c = 4; c <= 7; ++c) ASSERT_NEAR(got[c].r, rows[i][c].r, 0.5e-6 + 1e-15);
  }
  const auto* cmd = log->table("commands");
  ASSERT_NE(cmd, nullptr);
  ASSERT_EQ(cmd->rows.size(), 3u);
  EXPECT_EQ(formatCsvRow(cmd->rows[0]), "1,27027874177094,27027874317672,0.140578,1\n");
  EXPECT_EQ(formatCsvRow(cmd->rows[1]), "2,27027900115635,0,nan,-100\n");
  EXPECT_EQ(formatCsvRow(cmd->rows[2]), "3,27027900115700,0,inf,-100\n");
}

// max_run_bytes: the run goes on in run-0001.mcap, ... Each file stays under the limit, is
// complete and indexed on its own (every channel, its summary), and read in order they give
// every row. The chunk period is long, so each rotation falls in the middle of a chunk.
TEST(McapTelemetry, RotationKeepsEachFileCompleteIndexedAndUnderTheLimit) {
  const auto dir = test::freshTempDir("mcap_rotate");
  constexpr int kRows = 120000;
  {
    TelemetryOptions o;
    o.zstd_level = 0;  // uncompressed: the files fill quickly
    o.max_run_bytes = kMinRunBytes;
    o.chunk_period_ms = 60'000;
    o.queue_capacity_records = 1 << 18;
    auto w = TelemetryWriter::open(dir, o);
    ASSERT_TRUE(w.ok());
    auto s = (*w)->addStream("burst", {"i_count", "value_ms"});
    ASSERT_TRUE(s.ok());
    (*w)->writeRunConfig("[run]\nseconds = 1\n");
    for (int i = 0; i < kRows; ++i) ASSERT_TRUE((*s)->push({i, i * 0.25}));
  }
  const auto parts = telemetryMcapParts(dir);
  ASSERT_GE(parts.size(), 3u);
  EXPECT_EQ(parts[1].filename(), "run-0001.mcap");
  for (const auto& part : parts) {
    EXPECT_LE(std::filesystem::file_size(part), kMinRunBytes) << part;
    auto scan = scanMcap(part, nullptr);
    ASSERT_TRUE(scan.ok());
    EXPECT_TRUE(scan->complete) << part;
    EXPECT_TRUE(scan->problems.empty()) << part << ": " << scan->problems[0];
    EXPECT_EQ(scan->channels.size(), 2u) << part << ": the stream and /run/config";
    EXPECT_GE(scan->chunk_count, 1u);
  }
  auto log = readTelemetryMcap(dir);
  ASSERT_TRUE(log.ok());
  EXPECT_TRUE(log->complete);
  EXPECT_EQ(log->run_config_toml, "[run]\nseconds = 1\n");
  const auto& rows = log->table("burst")->rows;
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(kRows));
  for (int i = 0; i < kRows; ++i) ASSERT_EQ(rows[static_cast<std::size_t>(i)][0].i, i);
  EXPECT_EQ(log->metadata.at("telemetry_summary").at("burst.written_count"), std::to_string(kRows));
}

// A second writer on a run folder is refused, and the folder reads as in use (what `periscope
// runs prune` asks) exactly while its writer lives.
TEST(McapTelemetry, ARunFolderIsLockedWhileItsWriterLives) {
  const auto dir = test::freshTempDir("mcap_lock");
  EXPECT_FALSE(telemetryFolderInUse(dir));
  {
    auto a = TelemetryWriter::open(dir);
    ASSERT_TRUE(a.ok());
    EXPECT_TRUE(telemetryFolderInUse(dir));
    auto b = TelemetryWriter::open(dir);
    ASSERT_FALSE(b.ok());
    EXPECT_NE(b.error().message.find("being written by another run"), std::string::npos)
        << b.error().message;
  }
  EXPECT_FALSE(telemetryFolderInUse(dir));
}

// `body(dir)` in a child process whose `dir` is on a fresh tmpfs of `size` (a small disk);
// what it wrote is copied to `out` before the child exits with body's result. 77: no tmpfs
// could be mounted here (no mount namespace, as root or in a user namespace).
int onSmallTmpfs(const char* size, const std::filesystem::path& out,
                 const std::function<int(const std::filesystem::path&)>& body) {
  const auto mnt = test::freshTempDir("mcap_tmpfs_mnt");
  const pid_t child = ::fork();
  if (child == 0) {
    const uid_t uid = ::getuid();
    const gid_t gid = ::getgid();
    if (::unshare(CLONE_NEWNS) != 0) {
      if (::unshare(CLONE_NEWUSER | CLONE_NEWNS) != 0) ::_exit(77);
      auto put = [](const char* file, const std::string& text) { std::ofstream(file) << text; };
      put("/proc/self/setgroups", "deny");
      put("/proc/self/uid_map", "0 " + std::to_string(uid) + " 1");
      put("/proc/self/gid_map", "0 " + std::to_string(gid) + " 1");
    }
    if (::mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) ::_exit(77);
    const std::string opts = std::string("size=") + size;
    if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, opts.c_str()) != 0) ::_exit(77);
    const int rc = body(mnt / "run");
    std::error_code ec;
    std::filesystem::copy(mnt / "run", out, std::filesystem::copy_options::recursive, ec);
    ::_exit(ec ? 5 : rc);
  }
  int status = 0;
  if (child < 0 || ::waitpid(child, &status, 0) != child || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

// Rows of a busy stream until the recording stops; the failure sentence into `why` (off the
// small disk).
int recordUntilStopped(const std::filesystem::path& dir, TelemetryOptions o,
                       const std::filesystem::path& why) {
  o.queue_capacity_records = 1 << 16;
  auto w = TelemetryWriter::open(dir, o);
  if (!w) return 2;
  auto s = (*w)->addStream("burst", {"i_count", "value_ms"});
  if (!s) return 3;
  for (int i = 0; i < 400000 && (*w)->recordingFailure().empty(); ++i) {
    (*s)->push({i, i * 0.25});
    if (i % 2000 == 1999) (*w)->flush();
  }
  std::ofstream(why) << (*w)->recordingFailure();
  return (*w)->recordingFailure().empty() ? 4 : 0;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Rows 0, 1, 2, ... in order, as many as there are.
void expectCountingRows(const TelemetryLog& log) {
  ASSERT_NE(log.table("burst"), nullptr);
  const auto& rows = log.table("burst")->rows;
  EXPECT_GT(rows.size(), 1000u);
  for (std::size_t i = 0; i < rows.size(); ++i)
    ASSERT_EQ(rows[i][0].i, static_cast<std::int64_t>(i));
}

// The disk fills mid-run (a 512 KiB tmpfs): the recording stops naming ENOSPC, the writer goes
// on, and the file reads back up to the stop.
TEST(McapTelemetry, DiskFullMidRunStopsTheRecordingAndTheFileReadsUpToIt) {
  const auto out = test::freshTempDir("mcap_enospc_mid") / "run";
  TelemetryOptions o;
  o.zstd_level = 0;
  const int rc = onSmallTmpfs("512k", out, [&](const auto& dir) {
    return recordUntilStopped(dir, o, out.parent_path() / "why.txt");
  });
  if (rc == 77) GTEST_SKIP() << "no tmpfs can be mounted here (needs a mount namespace)";
  ASSERT_EQ(rc, 0);
  const std::string why = slurp(out.parent_path() / "why.txt");
  EXPECT_NE(why.find("the disk is full (ENOSPC)"), std::string::npos) << why;
  auto log = readTelemetryMcap(out / "run.mcap");
  ASSERT_TRUE(log.ok());
  EXPECT_FALSE(log->complete);
  expectCountingRows(*log);
}

// min_free_bytes: the recording stops while there is room, the file finished and complete.
TEST(McapTelemetry, LowFreeSpaceStopsTheRecordingBeforeTheDiskIsFull) {
  const auto out = test::freshTempDir("mcap_min_free") / "run";
  TelemetryOptions o;
  o.zstd_level = 0;
  o.min_free_bytes = 1'000'000;
  const int rc = onSmallTmpfs("3m", out, [&](const auto& dir) {
    return recordUntilStopped(dir, o, out.parent_path() / "why.txt");
  });
  if (rc == 77) GTEST_SKIP() << "no tmpfs can be mounted here (needs a mount namespace)";
  ASSERT_EQ(rc, 0);
  const std::string why = slurp(out.parent_path() / "why.txt");
  EXPECT_NE(why.find("telemetry.min_free_bytes = 1000000"), std::string::npos) << why;
  EXPECT_NE(why.find("stopped before the disk is full"), std::string::npos) << why;
  auto log = readTelemetryMcap(out / "run.mcap");
  ASSERT_TRUE(log.ok());
  EXPECT_TRUE(log->complete) << "finished while there was room";
  expectCountingRows(*log);
  EXPECT_LT(std::filesystem::file_size(out / "run.mcap"), 3u * 1024 * 1024 - 500'000);
}

// The disk fills as the run rotates into its second file: the first stays complete, the
// failure names the new file, and the run reads back up to the stop.
TEST(McapTelemetry, DiskFullDuringRotationKeepsTheFinishedFileComplete) {
  const auto out = test::freshTempDir("mcap_enospc_rotate") / "run";
  TelemetryOptions o;
  o.zstd_level = 0;
  o.max_run_bytes = kMinRunBytes;
  // Room for the first file (whole pages) and a few KiB: the second fails at its start.
  const int rc = onSmallTmpfs("1004k", out, [&](const auto& dir) {
    return recordUntilStopped(dir, o, out.parent_path() / "why.txt");
  });
  if (rc == 77) GTEST_SKIP() << "no tmpfs can be mounted here (needs a mount namespace)";
  ASSERT_EQ(rc, 0);
  const std::string why = slurp(out.parent_path() / "why.txt");
  EXPECT_NE(why.find("run-0001.mcap"), std::string::npos) << why;
  EXPECT_NE(why.find("ENOSPC"), std::string::npos) << why;
  auto first = scanMcap(out / "run.mcap", nullptr);
  ASSERT_TRUE(first.ok());
  EXPECT_TRUE(first->complete);
  auto log = readTelemetryMcap(out);
  ASSERT_TRUE(log.ok());
  expectCountingRows(*log);
}

// `periscope predict --log` and pose.log_file = a run: its /head/pose, from the folder or its
// run.mcap, held to the pose log's own checks; a file without head poses says so.
TEST(McapTelemetry, APoseLogIsReadFromARunsHeadPoses) {
  const auto dir = test::freshTempDir("mcap_pose_log");
  const auto rows = trackerPoses(300);
  {
    auto w = TelemetryWriter::open(dir);
    ASSERT_TRUE(w.ok());
    auto head =
        (*w)->addStream("head_pose", {"time_ns", "x_mm", "y_mm", "z_mm", "qw", "qx", "qy", "qz"});
    ASSERT_TRUE(head.ok());
    for (const auto& r : rows) ASSERT_TRUE((*head)->push(r));
  }
  for (const auto& path : {dir, dir / "run.mcap"}) {
    auto log = tracking::readPoseLog(path, 1e-3);
    ASSERT_TRUE(log.ok()) << path << ": " << log.error().message;
    ASSERT_EQ(log->samples.size(), rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i) {
      EXPECT_EQ(log->samples[i].time_ns, rows[i][0].i);
      EXPECT_NEAR(log->samples[i].position_mm.x(), rows[i][1].r, 0.5e-3 + 1e-12);
      EXPECT_NEAR(log->samples[i].orientation.w(), rows[i][4].r, 2e-6);
    }
  }
  const auto other = test::freshTempDir("mcap_pose_log_none");
  {
    auto w = TelemetryWriter::open(other);
    ASSERT_TRUE(w.ok());
    ASSERT_TRUE((*w)->addStream("burst", {"i_count"}).ok());
  }
  auto none = tracking::readPoseLog(other / "run.mcap");
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("no head poses (/head/pose)"), std::string::npos)
      << none.error().message;
}

TEST(McapTelemetry, FormatKeyIsValidated) {
  TelemetryConfig c;
  EXPECT_EQ(c.format, "mcap");
  EXPECT_EQ(c.options().format, TelemetryFormat::kMcap);
  c.format = "csv";
  EXPECT_EQ(c.options().format, TelemetryFormat::kCsv);
}

}  // namespace
}  // namespace periscope::core::mcap
