#!/usr/bin/env bash
# Start a throwaway PostgreSQL server on 127.0.0.1 for the shared-Optuna-study test and print its URL.
#
#   URL=$(bash scripts/start_postgres.sh)          # installs Debian's postgresql if missing (as root)
#   export SB3_MQLC_TEST_POSTGRES_URL="$URL"
#   bash scripts/start_postgres.sh --stop          # stop it again
#
# Only the URL goes to stdout; progress and errors go to stderr. Exits non-zero (with the reason on
# stderr) when no server can be installed or started, so callers can skip the test visibly.
# Settings: SB3_MQLC_PG_PORT (55000 + K), SB3_MQLC_PG_DATA (/tmp/sb3_mqlc_pg_K), SB3_MQLC_PG_DB (sb3_mqlc_test),
# where K (0-499) is derived from this checkout's path: two clones on one machine test side by side,
# each with its own server (set the variables if two paths ever share a K).
# The cluster listens on 127.0.0.1 only; user sb3_mqlc, password sb3_mqlc (a test cluster, not for data).
set -euo pipefail

CHECKOUT="$(cd "$(dirname "$0")/.." && pwd)"
K=$(( $(printf '%s' "$CHECKOUT" | cksum | cut -d' ' -f1) % 500 ))
PORT="${SB3_MQLC_PG_PORT:-$((55000 + K))}"
DATA="${SB3_MQLC_PG_DATA:-/tmp/sb3_mqlc_pg_$K}"
DB="${SB3_MQLC_PG_DB:-sb3_mqlc_test}"
PGUSER_NAME=sb3_mqlc
PGPASS=sb3_mqlc

if [ "${1:-}" = "--settings" ]; then echo "$PORT $DATA"; exit 0; fi  # this checkout's port and folder

log() { echo "start_postgres: $*" >&2; }

find_bindir() {
  local d
  for d in $(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V -r); do
    [ -x "$d/initdb" ] && [ -x "$d/pg_ctl" ] && { echo "$d"; return 0; }
  done
  if command -v initdb >/dev/null 2>&1 && command -v pg_ctl >/dev/null 2>&1; then
    dirname "$(command -v initdb)"; return 0
  fi
  return 1
}

BINDIR="$(find_bindir || true)"
if [ -z "$BINDIR" ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    log "installing Debian's postgresql (apt-get)"
    if ! { DEBIAN_FRONTEND=noninteractive apt-get update -qq >&2 \
           && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq postgresql >&2; }; then
      log "cannot install postgresql with apt-get"; exit 1
    fi
    BINDIR="$(find_bindir || true)"
  fi
fi
if [ -z "$BINDIR" ]; then
  log "no PostgreSQL server binaries (initdb, pg_ctl) found and none could be installed"; exit 1
fi

# PostgreSQL refuses to run as root: run the server as the 'postgres' system user then.
as_owner() {
  if [ "$(id -u)" = 0 ]; then
    id postgres >/dev/null 2>&1 || useradd --system --no-create-home postgres >&2
    runuser -u postgres -- "$@"
  else
    "$@"
  fi
}

if [ "${1:-}" = "--stop" ]; then
  if [ -f "$DATA/PG_VERSION" ]; then as_owner "$BINDIR/pg_ctl" -D "$DATA" -m fast stop >&2 || true; fi
  exit 0
fi

if [ ! -f "$DATA/PG_VERSION" ]; then
  log "initialising a cluster in $DATA"
  mkdir -p "$DATA"
  pwfile="$(mktemp)"
  echo "$PGPASS" >"$pwfile"
  if [ "$(id -u)" = 0 ]; then chown -R postgres "$DATA" "$pwfile"; fi
  chmod 700 "$DATA"
  as_owner "$BINDIR/initdb" -D "$DATA" -U "$PGUSER_NAME" --pwfile="$pwfile" --auth-local=trust \
    --auth-host=scram-sha-256 -E UTF8 >&2
  rm -f "$pwfile"
fi

if ! as_owner "$BINDIR/pg_ctl" -D "$DATA" status >/dev/null 2>&1; then
  log "starting the server on 127.0.0.1:$PORT"
  as_owner "$BINDIR/pg_ctl" -D "$DATA" -l "$DATA/server.log" -w -t 60 \
    -o "-c listen_addresses=127.0.0.1 -p $PORT -k $DATA -c max_connections=100" start >&2 \
    || { log "the server did not start; its log:"; tail -20 "$DATA/server.log" >&2 || true; exit 1; }
fi

export PGPASSWORD="$PGPASS"
PSQL=("$BINDIR/psql" -h 127.0.0.1 -p "$PORT" -U "$PGUSER_NAME" -d postgres -tAq)
if ! "${PSQL[@]}" -c "SELECT 1" >/dev/null 2>&1; then
  log "a server runs but does not accept $PGUSER_NAME on 127.0.0.1:$PORT (another cluster on that port?)"; exit 1
fi
if [ "$("${PSQL[@]}" -c "SELECT 1 FROM pg_database WHERE datname = '$DB'")" != 1 ]; then
  "${PSQL[@]}" -c "CREATE DATABASE $DB" >&2
fi
echo "postgresql://$PGUSER_NAME:$PGPASS@127.0.0.1:$PORT/$DB"
