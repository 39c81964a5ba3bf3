#ifndef VOREX_PROTO_DDS_ANNOUNCED_LOCATORS_H
#define VOREX_PROTO_DDS_ANNOUNCED_LOCATORS_H
/* What a remote DomainParticipant announced in its SPDP (participant discovery) message about
 * where it can be reached: its unicast and multicast locators for user data and for discovery.
 * Cyclone DDS 0.10 keeps them with its proxy participant but has no public call for them, so
 * this reads them through Cyclone's installed internal headers (C only, kept in this one file;
 * proto/dds/participant.h wraps it for C++). The layout used is the one of the headers this is
 * compiled against, which come with the library (Debian's cyclonedds-dev). */

#include <dds/dds.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vorex_dds_locator {
  int32_t kind; /* DDSI locator kind: 1 UDPv4, 2 UDPv6, 4 TCPv4, 8 TCPv6, 16 shared memory */
  uint32_t port;
  uint8_t address[16]; /* IPv4 in the last 4 bytes */
} vorex_dds_locator;

/* The domain state of "participant" (opaque), or NULL when it cannot be found. Valid as long as
 * the domain exists. */
void* vorex_dds_domain_of(dds_entity_t participant);

#define VOREX_DDS_PEER_UNKNOWN (-1) /* no participant with that GUID is known */
#define VOREX_DDS_PEER_LOCAL (-2)   /* the participant is one of this process's, on "domain" */

/* The locators the participant with GUID "guid" (16 bytes, as dds_guid_t) announced: their
 * count, of which the first "max" are copied to "out"; or VOREX_DDS_PEER_UNKNOWN or
 * VOREX_DDS_PEER_LOCAL. Thread-safe. */
int vorex_dds_announced_locators(void* domain, const uint8_t guid[16], vorex_dds_locator* out,
                                 int max);

#ifdef __cplusplus
}
#endif

#endif
