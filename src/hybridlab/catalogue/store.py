"""Opening the catalogue, adding entries and reading them back.

The catalogue is named by ``HYBRIDLAB_CATALOGUE``: a file path (SQLite), an
``sqlite:///…`` or ``postgresql://…`` URL; by default
``<user data folder>/hybridlab/catalogue.sqlite`` (``platformdirs.user_data_dir``).
The schema is brought to the newest Alembic revision when the catalogue is opened, under a
lock (a file lock for SQLite, an advisory lock for PostgreSQL), so that runs started
together do not race to create it. Every entry is written in one transaction; SQLite runs
in WAL mode with a busy timeout, so concurrent runs and sweeps wait for each other instead
of losing entries.
"""

from __future__ import annotations

import fcntl
import os
import re
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import sqlalchemy as sa

from hybridlab.catalogue.entry import Entry
from hybridlab.catalogue.schema import indices, runs
from hybridlab.errors import HybridlabError

HEAD = "0001"
"""The newest schema revision (``migrations/versions``)."""

BUSY_TIMEOUT = 60.0
"""Seconds an SQLite writer waits for another one before giving up."""


class CatalogueError(HybridlabError):
    """The catalogue cannot be opened, read or written."""


def default_location() -> str:
    """``HYBRIDLAB_CATALOGUE`` or the SQLite file in the user's data folder."""
    given = os.environ.get("HYBRIDLAB_CATALOGUE")
    if given:
        return given
    from platformdirs import user_data_dir

    return str(Path(user_data_dir("hybridlab")) / "catalogue.sqlite")


def url_of(location: str) -> str:
    """An SQLAlchemy URL for a location: a URL as it is, a path as an SQLite file."""
    if location.startswith("postgresql://"):  # the driver the package installs: psycopg 3
        return "postgresql+psycopg://" + location.removeprefix("postgresql://")
    if "://" in location:
        return location
    return f"sqlite:///{Path(location).expanduser().resolve()}"


@dataclass
class Catalogue:
    """An open catalogue (see the module)."""

    engine: sa.Engine
    location: str

    @classmethod
    def open(cls, location: str | None = None) -> Catalogue:
        """Open (and create or migrate) the catalogue at ``location`` (default: see module)."""
        where = location or default_location()
        url = url_of(where)
        try:
            if url.startswith("sqlite:"):
                path = Path(url.removeprefix("sqlite:///"))
                path.parent.mkdir(parents=True, exist_ok=True)
                engine = sa.create_engine(url, connect_args={"timeout": BUSY_TIMEOUT})
                sa.event.listen(engine, "connect", _sqlite_pragmas)
            else:
                engine = sa.create_engine(url, pool_pre_ping=True)
            catalogue = cls(engine, where)
            catalogue._migrate()
        except (sa.exc.SQLAlchemyError, OSError, ImportError) as err:
            raise CatalogueError(f"catalogue {where}: cannot open ({_reason(err)})") from None
        return catalogue

    def _migrate(self) -> None:
        with self._schema_lock(), self.engine.begin() as conn:
            if _revision(conn) == HEAD:
                return
            from alembic import command
            from alembic.config import Config

            config = Config()
            config.set_main_option("script_location", "hybridlab.catalogue:migrations")
            config.attributes["connection"] = conn
            command.upgrade(config, "head")

    @contextmanager
    def _schema_lock(self) -> Iterator[None]:
        if self.engine.dialect.name == "sqlite":
            lock = Path(str(self.engine.url.database) + ".lock")
            with open(lock, "a+b") as handle:
                fcntl.flock(handle, fcntl.LOCK_EX)
                try:
                    yield
                finally:
                    fcntl.flock(handle, fcntl.LOCK_UN)
        elif self.engine.dialect.name == "postgresql":
            with self.engine.connect() as conn:
                conn.execute(sa.text("SELECT pg_advisory_lock(52001)"))
                try:
                    yield
                finally:
                    conn.execute(sa.text("SELECT pg_advisory_unlock(52001)"))
                    conn.commit()
        else:
            yield

    def add(self, entry: Entry) -> int:
        """Write ``entry`` and its indices in one transaction; returns its id."""
        try:
            with self.engine.begin() as conn:
                key = conn.execute(runs.insert().values(**entry.row())).inserted_primary_key
                assert key is not None  # an insert of one row has its key
                run_id = key[0]
                rows = [{"run_id": run_id, **row} for row in entry.index_rows()]
                if rows:
                    conn.execute(indices.insert(), rows)
        except sa.exc.SQLAlchemyError as err:
            raise CatalogueError(
                f"catalogue {self.location}: cannot write ({_reason(err)})"
            ) from None
        return int(run_id)

    def select(
        self,
        method: str | None = None,
        since: str | None = None,
        where: str | None = None,
        ids: Sequence[int] | None = None,
    ) -> list[dict[str, Any]]:
        """Entries (as dicts, oldest first) that match every filter given.

        ``where`` is one or more comparisons ``NAME OP NUMBER`` joined by ``and`` (``OP``
        one of ``< <= > >= = !=``): an entry matches when some batch member's index
        ``NAME`` satisfies each.
        """
        query = sa.select(runs).order_by(runs.c.id)
        if method:
            query = query.where(runs.c.method == method)
        if since:
            query = query.where(runs.c.created >= since)
        if ids:
            query = query.where(runs.c.id.in_(list(ids)))
        for name, op, value in parse_where(where or ""):
            compare = _OPERATORS[op](indices.c.value, value)
            query = query.where(
                sa.exists().where(indices.c.run_id == runs.c.id, indices.c.name == name, compare)
            )
        with self.engine.connect() as conn:
            return [dict(row._mapping) for row in conn.execute(query)]

    def indices_of(self, run_ids: Sequence[int]) -> dict[int, list[dict[str, Any]]]:
        """Per run id, its index rows (name, member, value, unit) in the set's order."""
        query = (
            sa.select(indices)
            .where(indices.c.run_id.in_(list(run_ids)))
            .order_by(indices.c.run_id, indices.c.position, indices.c.member)
        )
        found: dict[int, list[dict[str, Any]]] = {int(i): [] for i in run_ids}
        with self.engine.connect() as conn:
            for row in conn.execute(query):
                found[int(row.run_id)].append(dict(row._mapping))
        return found

    def find_result(self, sha256: str) -> list[dict[str, Any]]:
        """Entries whose result file had this SHA-256."""
        with self.engine.connect() as conn:
            rows = conn.execute(sa.select(runs).where(runs.c.result_sha256 == sha256))
            return [dict(row._mapping) for row in rows]


_OPERATORS = {
    "<": lambda c, v: c < v,
    "<=": lambda c, v: c <= v,
    ">": lambda c, v: c > v,
    ">=": lambda c, v: c >= v,
    "=": lambda c, v: c == v,
    "==": lambda c, v: c == v,
    "!=": lambda c, v: c != v,
}
_COMPARISON = re.compile(r"\s*([A-Za-z_][A-Za-z0-9_]*)\s*(<=|>=|==|!=|<|>|=)\s*(\S+)\s*\Z")


def parse_where(text: str) -> list[tuple[str, str, float]]:
    """``"J2 < 5 and J4 >= 1"`` → ``[("J2", "<", 5.0), ("J4", ">=", 1.0)]``."""
    if not text.strip():
        return []
    found = []
    for part in re.split(r"\s+and\s+", text.strip(), flags=re.IGNORECASE):
        match = _COMPARISON.match(part)
        number = None
        if match:
            try:
                number = float(match.group(3))
            except ValueError:
                number = None
        if match is None or number is None:
            raise CatalogueError(
                f'--where {text!r}: expected comparisons such as "J2 < 5" (an index name, '
                "one of < <= > >= = !=, a number) joined by 'and'"
            )
        found.append((match.group(1), match.group(2), number))
    return found


def _revision(conn: sa.Connection) -> str | None:
    if not sa.inspect(conn).has_table("alembic_version"):
        return None
    return conn.execute(sa.text("SELECT version_num FROM alembic_version")).scalar()


def _sqlite_pragmas(dbapi_connection: Any, _record: Any) -> None:
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute(f"PRAGMA busy_timeout={int(BUSY_TIMEOUT * 1000)}")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.close()


def _reason(err: BaseException) -> str:
    text = str(getattr(err, "orig", None) or err).strip().splitlines()
    return text[0] if text else type(err).__name__
