#!/usr/bin/env bash
# Two "hosts" on one machine: two Linux network namespaces joined by a veth pair.
# Sourced by scripts/netns_sim.sh and scripts/netns_sweep.sh (needs root and iproute2):
#
#   source scripts/netns_pair.sh
#   netns_pair_up NS_A NS_B VETH_A VETH_B ADDR_A ADDR_B [multicast]
#
# deletes a leftover of the two namespaces, creates them, moves one veth end into each,
# gives them ADDR_A/24 and ADDR_B/24, brings lo and the veth ends up and, with
# `multicast`, routes 224.0.0.0/4 over the veth (DDS discovery). Each namespace then has
# only its loopback and its veth end, so no traffic leaves the pair. Deleting the
# namespaces (`ip netns del`) takes the veth pair with them.

netns_pair_up() {
    local nsa="$1" nsb="$2" va="$3" vb="$4" addr_a="$5" addr_b="$6" mcast="${7:-}"
    local ns dev pair
    for ns in "$nsa" "$nsb"; do
        ip netns del "$ns" 2>/dev/null || true  # a leftover of an interrupted run
    done
    ip netns add "$nsa"
    ip netns add "$nsb"
    ip link add "$va" type veth peer name "$vb"
    ip link set "$va" netns "$nsa"
    ip link set "$vb" netns "$nsb"
    ip -n "$nsa" addr add "$addr_a/24" dev "$va"
    ip -n "$nsb" addr add "$addr_b/24" dev "$vb"
    for pair in "$nsa:$va" "$nsb:$vb"; do
        ns="${pair%%:*}" dev="${pair##*:}"
        ip -n "$ns" link set lo up
        ip -n "$ns" link set "$dev" up
        if [[ "$mcast" == multicast ]]; then
            ip -n "$ns" route add 224.0.0.0/4 dev "$dev"  # discovery multicast over the veth
        fi
    done
}

netns_pair_down() {  # NS_A NS_B VETH_A: kill what is still in the namespaces, delete them
    local nsa="$1" nsb="$2" va="$3" ns pid
    for ns in "$nsa" "$nsb"; do  # anything of ours still in a namespace, by pid
        for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$pid" 2>/dev/null; done
    done
    ip netns del "$nsa" 2>/dev/null
    ip netns del "$nsb" 2>/dev/null
    ip link del "$va" 2>/dev/null  # only if it was left in the root namespace
    return 0
}
