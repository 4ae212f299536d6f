"""Zenoh access control for a system on mutual TLS: each identity may send only as its own agents.

A message travels on "<prefix>/from/<sender>/<topic>" (see zenoh_transport),
so who sends is part of the key, and a rule on keys is a rule on senders.
Zenoh checks every message a session receives against the certificate
common name of the link it came on (an `ingress` rule), before it reaches
the application:

- a process group G may put on "<prefix>/from/<a>/**", declare the liveliness
  token "<prefix>/alive/<a>" and serve (declare queryables, reply)
  "<prefix>/agent/<a>/**", for each agent a of G, and nothing else of those;
- `operator` may query "<prefix>/agent/**" (`agents status`, `agents stop`);
- `router` may send anything: a router forwards what its clients sent, and
  it is the router that checks each client on the way in;
- every link may subscribe and ask for liveliness: reading is not restricted.

What a session sends is let through (`egress`): the receiving side decides.
Anything no rule allows is denied, as is every message on a link that is
not TLS. The receiving agent then checks that the envelope's sender is the
one the key names (agent.receive), so an authenticated group can neither
put under another group's agents nor sign an envelope as one of them.
"""

from __future__ import annotations

from .zenoh_tls import OPERATOR, ROUTER

EVERYTHING = [
    "put",
    "delete",
    "declare_subscriber",
    "query",
    "reply",
    "declare_queryable",
    "liveliness_token",
    "declare_liveliness_subscriber",
    "liveliness_query",
]
READING = ["declare_subscriber", "declare_liveliness_subscriber", "liveliness_query"]


def _rule(id_: str, messages: list[str], keys: list[str], flow: str = "ingress") -> dict:
    return {"id": id_, "messages": messages, "flows": [flow], "permission": "allow", "key_exprs": keys}


def _group(group: str, agents: list[str], prefix: str) -> list[dict]:
    return [
        _rule(f"{group}-sends", ["put"], [f"{prefix}/from/{a}/**" for a in agents]),
        _rule(f"{group}-lives", ["liveliness_token"], [f"{prefix}/alive/{a}" for a in agents]),
        _rule(f"{group}-serves", ["declare_queryable", "reply"], [f"{prefix}/agent/{a}/**" for a in agents]),
    ]


def access_control(groups: dict[str, list[str]], prefix: str) -> dict:
    """Zenoh's `access_control` section for these process groups (group ↦ its agents' names)."""
    rules = [
        _rule("sending", EVERYTHING, ["**"], "egress"),
        _rule("reading", READING, [f"{prefix}/**"]),
        _rule("forwarding", EVERYTHING, ["**"]),
        _rule("operating", ["query"], [f"{prefix}/agent/**"]),
    ]
    subjects = [
        {"id": "tls", "link_protocols": ["tls"]},
        {"id": ROUTER, "cert_common_names": [ROUTER]},
        {"id": OPERATOR, "cert_common_names": [OPERATOR]},
    ]
    policies = [
        {"rules": ["sending", "reading"], "subjects": ["tls"]},
        {"rules": ["forwarding"], "subjects": [ROUTER]},
        {"rules": ["operating"], "subjects": [OPERATOR]},
    ]
    for group, agents in groups.items():
        rules += _group(group, agents, prefix)
        subjects.append({"id": f"group-{group}", "cert_common_names": [group]})
        policies.append(
            {"rules": [f"{group}-{what}" for what in ("sends", "lives", "serves")], "subjects": [f"group-{group}"]}
        )
    return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects, "policies": policies}


def of_system(data: dict, prefix: str) -> dict:
    """The access control of a loaded system file (its process groups and their agents)."""
    from .launcher import groups

    return access_control({g: [s["name"] for s in specs] for g, specs in groups(data).items()}, prefix)
