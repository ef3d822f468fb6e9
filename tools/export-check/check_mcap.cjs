// Reads an MCAP file with @mcap/core (streamed, and indexed through its summary), deserialises its
// one message with @foxglove/rosmsg2-serialization from the schema the file carries, and prints
// what it found as JSON for tests/export/clients_test.py.
"use strict";
const fs = require("fs");
const { McapStreamReader, McapIndexedReader } = require("@mcap/core");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

async function main() {
  const bytes = fs.readFileSync(process.argv[2]);
  // streamed: every record in file order, CRCs checked
  const stream = new McapStreamReader({ validateCrcs: true });
  stream.append(bytes);
  const schemas = new Map(), channels = new Map(), messages = [];
  let header = null, footer = null;
  for (let r; (r = stream.nextRecord()); ) {
    if (r.type === "Header") header = r;
    if (r.type === "Schema") schemas.set(r.id, r);
    if (r.type === "Channel") channels.set(r.id, r);
    if (r.type === "Message") messages.push(r);
    if (r.type === "Footer") footer = r;
  }
  if (!stream.done()) throw new Error("the stream reader did not reach the end magic");
  // indexed: through the summary's chunk index and message index
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
  };
  const indexed = await McapIndexedReader.Initialize({ readable });
  const indexedMessages = [];
  for await (const m of indexed.readMessages()) indexedMessages.push(m);

  const channel = channels.get(messages[0].channelId);
  const schema = schemas.get(channel.schemaId);
  const definitions = parse(new TextDecoder().decode(schema.data), { ros2: true });
  const reader = new MessageReader(definitions);
  const msg = reader.readMessage(messages[0].data);
  const same = Buffer.compare(Buffer.from(indexedMessages[0].data), Buffer.from(messages[0].data));
  process.stdout.write(
    JSON.stringify({
      profile: header.profile,
      footer_summary_start: Number(footer.summaryStart),
      schema_name: schema.name,
      schema_encoding: schema.encoding,
      message_encoding: channel.messageEncoding,
      topic: channel.topic,
      messages: messages.length,
      indexed_messages: indexedMessages.length,
      indexed_same_bytes: same === 0,
      statistics_messages: Number(indexed.statistics.messageCount),
      message: msg,
    }, (key, value) => (ArrayBuffer.isView(value) ? Array.from(value) : value)),
  );
}

main().catch((e) => {
  process.stderr.write(String(e.stack || e) + "\n");
  process.exit(1);
});
