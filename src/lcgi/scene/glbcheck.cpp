#include "lcgi/scene/glbcheck.h"

#include <array>

#include "lcgi/util/error.h"

namespace lcgi {
namespace {

constexpr uint32_t kJsonChunk = 0x4E4F534Au;  // "JSON"
constexpr uint64_t kHeaderBytes = 12, kChunkHeaderBytes = 8;

uint32_t LittleEndian32(const unsigned char* b) {
  return uint32_t{b[0]} | uint32_t{b[1]} << 8 | uint32_t{b[2]} << 16 | uint32_t{b[3]} << 24;
}

}  // namespace

bool LooksLikeGlb(std::string_view bytes) {
  return bytes.substr(0, 4) == "glTF";
}

void CheckGlbStructure(std::istream& in, uint64_t fileBytes, const std::string& path) {
  const auto fail = [&path](const std::string& what) {
    throw Error(path + ": not a valid GLB file: " + what);
  };
  std::array<unsigned char, kHeaderBytes> header{};
  in.clear();
  in.seekg(0);
  if (fileBytes < kHeaderBytes ||
      !in.read(reinterpret_cast<char*>(header.data()), static_cast<std::streamsize>(kHeaderBytes)))
    fail("shorter than its 12-byte header");
  if (std::string_view(reinterpret_cast<const char*>(header.data()), 4) != "glTF")
    fail("no 'glTF' magic");
  const uint32_t version = LittleEndian32(header.data() + 4);
  if (version != 2) fail("version " + std::to_string(version) + ", not 2");
  const uint64_t length = LittleEndian32(header.data() + 8);
  if (length > fileBytes)
    fail("its header gives a length of " + std::to_string(length) + " bytes, the file has " +
         std::to_string(fileBytes));
  if (length < kHeaderBytes + kChunkHeaderBytes) fail("no chunk within its length");
  for (uint64_t offset = kHeaderBytes, index = 0; offset < length; ++index) {
    if (offset + kChunkHeaderBytes > length)
      fail("chunk " + std::to_string(index) + " at byte " + std::to_string(offset) +
           " has no room for its 8-byte header");
    std::array<unsigned char, kChunkHeaderBytes> chunk{};
    in.seekg(static_cast<std::streamoff>(offset));
    if (!in.read(reinterpret_cast<char*>(chunk.data()),
                 static_cast<std::streamsize>(kChunkHeaderBytes)))
      fail("cannot read chunk " + std::to_string(index) + "'s header");
    const uint64_t bytes = LittleEndian32(chunk.data());
    if (index == 0 && LittleEndian32(chunk.data() + 4) != kJsonChunk)
      fail("its first chunk is not of type JSON");
    if (offset + kChunkHeaderBytes + bytes > length)
      fail("chunk " + std::to_string(index) + " at byte " + std::to_string(offset) + " claims " +
           std::to_string(bytes) + " bytes, past the end of the file's " + std::to_string(length) +
           "-byte length");
    offset += kChunkHeaderBytes + bytes;
  }
  in.clear();
  in.seekg(0);
}

}  // namespace lcgi
