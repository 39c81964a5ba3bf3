#include "proto/dds/announced_locators.h"

#include <string.h>

#include "dds/ddsi/ddsi_domaingv.h"
#include "dds/ddsi/ddsi_entity_index.h"
#include "dds/ddsi/ddsi_plist.h"
#include "dds/ddsi/ddsi_proxy_participant.h"
#include "dds/ddsi/ddsi_serdata.h"
#include "dds/ddsi/ddsi_sertype.h"
#include "dds/ddsi/q_bswap.h"
#include "dds/ddsi/q_thread.h"

/* The domain state is what every sample's type points to once registered in the domain: read
 * the sample a fresh DCPSParticipant reader holds for "participant" itself. */
void* vorex_dds_domain_of(dds_entity_t participant) {
  const dds_entity_t reader =
      dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, NULL, NULL);
  if (reader < 0) return NULL;
  struct ddsi_serdata* sample = NULL;
  dds_sample_info_t info;
  void* domain = NULL;
  if (dds_readcdr(reader, &sample, 1, &info, DDS_ANY_STATE) == 1) {
    domain = ddsrt_atomic_ldvoidp(&sample->type->gv);
    ddsi_serdata_unref(sample);
  }
  dds_delete(reader);
  return domain;
}

static int copy_locators(const nn_locators_t* list, int n, vorex_dds_locator* out, int max) {
  for (const struct nn_locators_one* l = list->first; l != NULL; l = l->next, ++n) {
    if (n >= max) continue;
    out[n].kind = l->loc.kind;
    out[n].port = l->loc.port;
    memcpy(out[n].address, l->loc.address, sizeof out[n].address);
  }
  return n;
}

int vorex_dds_announced_locators(void* domain, const uint8_t guid[16], vorex_dds_locator* out,
                                 int max) {
  struct ddsi_domaingv* gv = domain;
  if (gv == NULL) return VOREX_DDS_PEER_UNKNOWN;
  ddsi_guid_t g;
  memcpy(&g, guid, sizeof g);
  g = nn_ntoh_guid(g);
  /* The entity index may only be used by a thread that is "awake" in the domain (so that its
   * garbage collector keeps what the thread looks at). */
  struct thread_state* thread = lookup_thread_state();
  thread_state_awake(thread, gv);
  int n = VOREX_DDS_PEER_UNKNOWN;
  if (entidx_lookup_participant_guid(gv->entity_index, &g) != NULL) {
    n = VOREX_DDS_PEER_LOCAL;
  } else {
    struct ddsi_proxy_participant* proxy =
        entidx_lookup_proxy_participant_guid(gv->entity_index, &g);
    if (proxy != NULL) {
      ddsrt_mutex_lock(&proxy->e.lock);
      const ddsi_plist_t* p = proxy->plist;
      n = 0;
      if (p->present & PP_UNICAST_LOCATOR) n = copy_locators(&p->unicast_locators, n, out, max);
      if (p->present & PP_MULTICAST_LOCATOR) n = copy_locators(&p->multicast_locators, n, out, max);
      if (p->present & PP_DEFAULT_UNICAST_LOCATOR)
        n = copy_locators(&p->default_unicast_locators, n, out, max);
      if (p->present & PP_DEFAULT_MULTICAST_LOCATOR)
        n = copy_locators(&p->default_multicast_locators, n, out, max);
      if (p->present & PP_METATRAFFIC_UNICAST_LOCATOR)
        n = copy_locators(&p->metatraffic_unicast_locators, n, out, max);
      if (p->present & PP_METATRAFFIC_MULTICAST_LOCATOR)
        n = copy_locators(&p->metatraffic_multicast_locators, n, out, max);
      ddsrt_mutex_unlock(&proxy->e.lock);
    }
  }
  thread_state_asleep(thread);
  return n;
}
