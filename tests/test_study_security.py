"""The study server as a service facing strangers (docs/RELIABILITY.md, "The study server").

A full disk during an answer, tokens for every participant and the experimenter, the Host
check and the body limit, records that replay and aggregate must refuse, paths of the wrong
type, a study folder that cannot be written, a study too large for the machine, and the
participant id's check. Over real HTTP (the server in a thread of this process) where the
server's answer is what is tested.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import logging
import os
import shutil
import socket
import subprocess
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np
import pytest
from conftest import run_python_module
from study_support import bearer, served, study_config

from pipelines.framework import ConfigError, check
from pipelines.replay import main as replay_main
from pipelines.study.access import ACCESS_FILE
from pipelines.study.config import Config, participant_id
from pipelines.study.learner import FEEDBACK_FILE, SESSION_FILE, build_learner, read_session
from pipelines.study.serve import check_sessions
from pipelines.study.serve import main as study_main
from pipelines.study.server import MAX_BODY, create_app
from pipelines.study.session import Session
from pipelines.study_aggregate import main as aggregate_main
from rrc.io import read_feedback


@pytest.fixture(scope="module")
def learner(tmp_path_factory):
    return build_learner(study_config(tmp_path_factory.mktemp("out"), "human=boltzmann"))


@pytest.fixture(scope="module")
def finished(tmp_path_factory, learner) -> Path:
    """A finished session of the simulated human (8 answers), ``<study>/p1``: copy it."""
    folder = tmp_path_factory.mktemp("finished") / "p1"
    session = Session(learner, folder, "p1", "simulated")
    while not session.done:
        session.simulate(None, session.pending.query_id)
    return folder


def _copy(finished: Path, study: Path, participant: str = "p1") -> Path:
    shutil.copytree(finished, study / participant)
    return study / participant


def _lines(folder: Path) -> list[dict]:
    return [json.loads(line) for line in (folder / FEEDBACK_FILE).read_text().splitlines()]


def _write_lines(folder: Path, lines: list[dict]) -> None:
    (folder / FEEDBACK_FILE).write_text("".join(json.dumps(line) + "\n" for line in lines))


def _one_line_exit_2(run, capsys) -> str:
    """Run ``run()`` (a command's ``main``): it must exit 2 with one line on stderr."""
    with pytest.raises(SystemExit) as caught:
        run()
    error = capsys.readouterr().err.strip()
    assert caught.value.code == 2, error
    assert error.startswith("error: ") and "\n" not in error and "; allowed: " in error, error
    return error


@contextlib.contextmanager
def tmpfs(path: Path, *options: str):
    """A tmpfs mounted at ``path`` (root only); the test is skipped where mounting fails."""
    path.mkdir(parents=True, exist_ok=True)
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", ",".join(options), "tmpfs",
                              str(path)], capture_output=True, text=True, check=False)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here (root and mount(8) needed): "
                    f"{mounted.stderr.strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], check=False)


def _fill(folder: Path) -> Path:
    """Fill the file system of ``folder`` to the last byte; the filler's path."""
    filler = folder / "filler"
    with filler.open("wb", buffering=0) as handle:
        for size in (65536, 4096, 1):
            with contextlib.suppress(OSError):
                while True:
                    handle.write(b"\0" * size)
    return filler


# --- 1. a full disk during an answer ---------------------------------------------------------


@pytest.mark.parametrize("belief", [(), ("belief=particles", "belief.n=300")],
                         ids=["grid", "particles"])
def test_a_full_disk_fails_an_answer_whole_and_the_session_finishes_each_answer_once(
        tmp_path, belief):
    """Every answer fails once on a full disk, then is taken once there is space: the file
    holds each answer once, and replaying it gives the live posterior exactly (particles too:
    the failed update's draws are given back)."""
    learner = build_learner(study_config(tmp_path, "human=boltzmann", *belief))
    with tmpfs(tmp_path / "small", "size=400k") as small, served(
            create_app(learner, small / "study")) as client:
        auth = client.bearer_for("p1")
        opened = client.post("/api/sessions/p1/open", json={}, headers=auth).json()
        tab, state = opened["tab"], opened["state"]
        feedback = small / "study" / "p1" / FEEDBACK_FILE
        while not state["done"]:
            before = feedback.read_bytes() if feedback.exists() else b""
            filler = _fill(small)
            refused = client.post("/api/sessions/p1/simulate", headers=auth, json={
                "tab": tab, "query_id": state["query"]["id"]})
            assert refused.status_code == 507, refused.text
            error = refused.json()["error"]
            assert error.startswith("answer: not recorded (") and "disk full" in error
            assert "\n" not in error and "; allowed: " in error
            assert (feedback.read_bytes() if feedback.exists() else b"") == before
            assert [path.name for path in feedback.parent.iterdir()
                    if path.name.startswith(".")] == []  # no temporary file left
            filler.unlink()
            answered = client.post("/api/sessions/p1/simulate", headers=auth, json={
                "tab": tab, "query_id": state["query"]["id"]})  # the same query again
            assert answered.status_code == 200, answered.text
            state = answered.json()
        records = read_feedback(feedback)
        assert [record.metadata["number"] for record in records] == list(range(1, 9))
        assert len({record.metadata["query_id"] for record in records}) == 8
        stored = read_session(feedback.parent)  # every check of replay passes
        replayed = learner.replay(stored.records, "p1", feedback)[-1]
        live = client.get("/api/sessions/p1/posterior", headers=auth).json()
        np.testing.assert_array_equal(replayed.rewards, live["rewards"])
        np.testing.assert_array_equal(replayed.probabilities, live["probabilities"])
        assert check_sessions(learner, small / "study") == ["p1"]  # a restart takes it


@pytest.mark.parametrize("tail", [b'{"format": "rrc.feedback", "vers',
                                  b'{"format": "rrc.feedback", "vers{"format": "rrc.f\n',
                                  b"not a record\n"],
                         ids=["cut_short", "glued", "invalid"])
def test_a_torn_or_invalid_last_line_is_dropped_with_a_warning(tmp_path, learner, finished,
                                                                tail, capsys, caplog):
    folder = _copy(finished, tmp_path / "study")
    lines = _lines(folder)[:5]
    _write_lines(folder, lines)
    good = (folder / FEEDBACK_FILE).read_bytes()
    with (folder / FEEDBACK_FILE).open("ab") as handle:
        handle.write(tail)
    with caplog.at_level(logging.WARNING):
        replay_main([str(folder)])
        assert capsys.readouterr().out.startswith("replayed 5 answers of p1")
        aggregate_main([str(tmp_path / "study")])
        assert "p1: 5 answers" in capsys.readouterr().out
    warnings = [record.getMessage() for record in caplog.records]
    assert len(warnings) == 2 and all(f"{FEEDBACK_FILE}:6: dropped the last line" in message
                                      for message in warnings), warnings
    assert (folder / FEEDBACK_FILE).read_bytes() == good + tail  # replay only reads
    resumed = Session(learner, folder, "p1", "simulated")  # the server cuts it, then appends
    assert (folder / FEEDBACK_FILE).read_bytes() == good and len(resumed.records) == 5
    resumed.simulate(None, resumed.pending.query_id)
    assert [record.metadata["number"] for record in read_feedback(folder / FEEDBACK_FILE)] == [
        1, 2, 3, 4, 5, 6]


# --- 2. tokens, the Host check, the body limit -----------------------------------------------


@pytest.fixture
def client(tmp_path, learner):
    with served(create_app(learner, tmp_path / "study")) as client:
        client.study_dir = tmp_path / "study"
        yield client


def _participants(client) -> list[str]:
    return sorted(path.name for path in client.study_dir.glob("*") if path.is_dir())


def test_every_participant_request_needs_that_participant_s_token(client):
    mine, theirs = client.bearer_for("p1"), client.bearer_for("p2")
    opened = client.post("/api/sessions/p1/open", json={}, headers=mine).json()
    query_id = opened["state"]["query"]["id"]
    for headers, status in (({}, 401), (theirs, 403), (bearer("guessed"), 403),
                            ({"Authorization": "Basic cDE6cDE="}, 401)):
        for method, path, body in (("POST", "open", {"take_over": True}),
                                   ("POST", "simulate", {"tab": opened["tab"],
                                                         "query_id": query_id}),
                                   ("GET", f"state?tab={opened['tab']}", None),
                                   ("GET", "posterior", None),
                                   ("POST", "consent", {"tab": opened["tab"], "agree": True}),
                                   ("POST", "skip", {"tab": opened["tab"],
                                                     "query_id": query_id}),
                                   ("POST", "undo", {"tab": opened["tab"]}),
                                   ("POST", "questionnaire", {"tab": opened["tab"],
                                                              "answers": {}})):
            response = client.request(method, f"/api/sessions/p1/{path}", json=body,
                                      headers=headers)
            assert response.status_code == status, (headers, path, response.text)
            error = response.json()["error"]
            assert error.startswith("token: ") and "; allowed: " in error and "\n" not in error
    assert not (client.study_dir / "p1" / FEEDBACK_FILE).exists()  # nothing was answered
    taken = client.post("/api/sessions/p1/open", json={"take_over": True}, headers=mine)
    assert taken.status_code == 200 and taken.json()["tab"] != opened["tab"]
    # the experimenter reads a session, and answers none
    experimenter = client.experimenter()
    assert client.get("/api/sessions/p1/posterior", headers=experimenter).status_code == 200
    assert client.post("/api/sessions/p1/open", json={"take_over": True},
                       headers=experimenter).status_code == 403


def test_no_get_creates_a_session_and_only_an_authenticated_open_does(client):
    experimenter = client.experimenter()
    for number in range(60):
        for headers in ({}, experimenter):
            response = client.get(f"/api/sessions/new{number}/posterior", headers=headers)
            assert response.status_code in (401, 403, 404), response.text
        assert client.get(f"/api/sessions/new{number}/state?tab=x").status_code == 401
        assert client.post(f"/api/sessions/new{number}/open", json={}).status_code == 401
    linked = client.bearer_for("new1")
    unopened = client.get("/api/sessions/new1/state?tab=x", headers=linked)
    assert unopened.status_code == 404 and unopened.json()["error"].startswith(
        "participant: 'new1' has no session yet")
    assert _participants(client) == []
    assert client.post("/api/sessions/new1/open", json={}, headers=linked).status_code == 200
    assert _participants(client) == ["new1"]


def test_the_study_lists_participants_to_the_experimenter_alone(client):
    client.post("/api/sessions/p1/open", json={}, headers=client.bearer_for("p1"))
    for headers in ({}, client.bearer_for("p1"), bearer("guessed")):
        shown = client.get("/api/study", headers=headers).json()
        assert "participants" not in shown and shown["n_queries"] == 8
    assert client.get("/api/study", headers=client.experimenter()).json()["participants"] == [
        "p1"]


def test_links_are_made_by_the_experimenter_and_kept_0600(client):
    assert client.post("/api/links", json={"n": 2}).status_code == 401
    assert client.post("/api/links", json={"n": 2},
                       headers=client.bearer_for("p1")).status_code == 403
    made = client.post("/api/links", json={"n": 2, "participants": ["ada"]},
                       headers=client.experimenter())
    assert made.status_code == 200
    links = made.json()["links"]
    assert sorted(links) == ["ada", "p2", "p3"]  # p1 already has a link
    for participant, address in links.items():
        path, token = address.split("?token=")
        assert path == f"/session/{participant}" and len(token) >= 40
        assert client.post(f"/api/sessions/{participant}/open", json={},
                           headers=bearer(token)).status_code == 200
    assert os.stat(client.study_dir / ACCESS_FILE).st_mode & 0o777 == 0o600
    assert client.post("/api/links", json={"participants": ["../up"]},
                       headers=client.experimenter()).status_code == 422


def test_the_links_command_prints_links_that_open_sessions(tmp_path, learner):
    study_dir = tmp_path / "study"
    finished_run = run_python_module("pipelines.study", "links", "n=2", "experiment=study_smoke",
                                     f"paths.outputs={tmp_path}", f"study_dir={study_dir}")
    assert finished_run.returncode == 0, finished_run.stderr
    printed = finished_run.stdout.splitlines()
    assert [line.split()[0] for line in printed[:2]] == ["p1", "p2"]
    with served(create_app(learner, study_dir)) as client:
        for line in printed[:2]:
            participant, address = line.split()
            token = urlsplit(address).query.removeprefix("token=")
            assert client.post(f"/api/sessions/{participant}/open", json={},
                               headers=bearer(token)).status_code == 200
    assert os.stat(study_dir / ACCESS_FILE).st_mode & 0o777 == 0o600


@pytest.mark.parametrize("host", ["evil.example", "evil.example:8020", "127.0.0.1.evil.example",
                                  ""])
def test_a_host_header_that_is_not_the_server_s_is_refused(client, host):
    response = client.post("/api/sessions/p1/open", json={}, headers={
        "Host": host, **client.bearer_for("p1")})
    assert response.status_code == 421
    assert response.json()["error"].startswith(f"host: got {host!r}; allowed: ")
    assert _participants(client) == []
    assert client.get("/api/study", headers={"Host": "localhost:1234"}).status_code == 200


def test_a_proxy_s_public_name_is_taken_when_allowed(tmp_path, learner):
    config = learner.config.model_copy(update={"allowed_hosts": ["study.example.org"]})
    proxied = dataclasses.replace(learner, config=config)
    with served(create_app(proxied, tmp_path / "study")) as client:
        for host, status in (("study.example.org", 200), ("study.example.org:443", 200),
                             ("127.0.0.1:8020", 200), ("other.example.org", 421)):
            assert client.get("/api/study", headers={"Host": host}).status_code == status


def _raw(client, head: bytes, chunks=()) -> tuple[int, dict]:
    """Send ``head`` and ``chunks`` on a socket of their own; the status and JSON body."""
    address = urlsplit(str(client.base_url))
    with socket.create_connection((address.hostname, address.port), timeout=60) as raw:
        raw.sendall(head)
        with contextlib.suppress(OSError):  # the server may stop reading, and close
            for chunk in chunks:
                raw.sendall(chunk)
        response = b""
        while b"\r\n\r\n" not in response or len(response.split(b"\r\n\r\n", 1)[1]) < int(
                response.split(b"content-length: ", 1)[1].split(b"\r\n", 1)[0]
                if b"content-length: " in response else 0):
            try:
                data = raw.recv(65536)
            except ConnectionResetError:  # the server closed on a body it did not read
                data = b""
            if not data:
                break
            response += data
    status = int(response.split(b" ", 2)[1])
    return status, json.loads(response.split(b"\r\n\r\n", 1)[1])


def test_a_body_over_the_limit_is_refused_before_it_is_parsed(client):
    token = client.bearer_for("p1")["Authorization"].encode()
    head = (b"POST /api/sessions/p1/open HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: " + token
            + b"\r\nContent-Type: application/json\r\nConnection: close\r\n")
    status, body = _raw(client, head + b"Content-Length: 209715200\r\n\r\n")
    assert status == 413 and body["error"] == (f"request: got a body of 209715200 bytes; "
                                               f"allowed: at most {MAX_BODY} bytes")
    chunk = b"%x\r\n%s\r\n" % (65536, b" " * 65536)
    status, body = _raw(client, head + b"Transfer-Encoding: chunked\r\n\r\n",
                        [chunk] * (MAX_BODY // 65536 + 2) + [b"0\r\n\r\n"])
    assert status == 413 and body["error"].startswith("request: got a body of more than")
    assert _participants(client) == []
    assert client.post("/api/sessions/p1/open", json={"tab": None},
                       headers=client.bearer_for("p1")).status_code == 200


# --- 3. what replay and aggregate read --------------------------------------------------------


def _damage(case: str, folder: Path, finished: Path, study: Path) -> None:
    lines = _lines(folder)
    if case == "duplicated":
        lines[2] = lines[1]
    elif case == "more_than_n_queries":  # a ninth record, numbered as the next
        lines.append({**lines[-1], "metadata": {**lines[-1]["metadata"], "number": 9}})
    elif case in ("beta_-inf", "beta_-1000", "beta_1e300"):
        lines[2]["beta"] = {"beta_-inf": "-inf", "beta_-1000": -1000.0,
                            "beta_1e300": 1e300}[case]
    elif case == "1000_made_up_choices":
        rng = np.random.default_rng(0)
        lines[2]["choice_features"] = rng.normal(size=(1000, 3)).tolist()
        lines[2]["shown"] = lines[2]["labels"] = None
    if case == "another_participant_s":  # p1's records in the folder of p2
        os.rename(folder, study / "p2")
        description = json.loads((study / "p2" / SESSION_FILE).read_text())
        (study / "p2" / SESSION_FILE).write_text(json.dumps({**description,
                                                             "participant": "p2"}))
        return
    if case == "copied_folder":
        shutil.copytree(folder, study / "p1-copy")
        return
    _write_lines(folder, lines)


DAMAGES = {
    "duplicated": "feedback.jsonl:3: metadata.number: got 2; allowed: 3",
    "more_than_n_queries": "feedback.jsonl: 9 queries asked; allowed: at most n_queries = 8",
    "another_participant_s": 'feedback.jsonl:1: metadata.participant: got "p1"; allowed: "p2"',
    "copied_folder": "session.json: participant: got 'p1' in the folder 'p1-copy'; allowed:",
    "beta_-inf": "feedback.jsonl:3: ",
    "beta_-1000": "feedback.jsonl:3: ",
    "beta_1e300": "feedback.jsonl:3: ",
    "1000_made_up_choices": "feedback.jsonl:3: choice_features: got 1000 choices",
}


@pytest.mark.parametrize("case", list(DAMAGES))
def test_replay_and_aggregate_refuse_records_the_session_could_not_have_written(
        tmp_path, finished, case, capsys):
    study = tmp_path / "study"
    folder = _copy(finished, study)
    _damage(case, folder, finished, study)
    damaged = {"another_participant_s": study / "p2", "copied_folder": study / "p1-copy"}.get(
        case, folder)
    for run in (lambda: replay_main([str(damaged)]), lambda: aggregate_main([str(study)])):
        error = _one_line_exit_2(run, capsys)
        assert DAMAGES[case] in error, error
    assert not (study / "sessions.csv").exists() and not (damaged / "replay").exists()


def _wrong_type(case: str, folder: Path, study: Path) -> Path:
    """Put a path of the wrong type in place; the path named in the error."""
    deep = b"[" * 200_000 + b"]" * 200_000
    if case == "feedback_a_directory":
        (folder / FEEDBACK_FILE).unlink()
        (folder / FEEDBACK_FILE).mkdir()
        return folder / FEEDBACK_FILE
    if case == "feedback_a_fifo":
        (folder / FEEDBACK_FILE).unlink()
        os.mkfifo(folder / FEEDBACK_FILE)
        return folder / FEEDBACK_FILE
    if case == "session_a_fifo":
        (folder / SESSION_FILE).unlink()
        os.mkfifo(folder / SESSION_FILE)
        return folder / SESSION_FILE
    if case == "session_nested_200000_deep":
        (folder / SESSION_FILE).write_bytes(deep)
        return folder / SESSION_FILE
    if case == "a_record_nested_200000_deep":
        lines = (folder / FEEDBACK_FILE).read_bytes().split(b"\n")
        lines[1] = deep
        (folder / FEEDBACK_FILE).write_bytes(b"\n".join(lines))
        return folder / FEEDBACK_FILE
    if case == "replay_a_file":
        (folder / "replay").write_text("a file")
        return folder / "replay"
    if case == "sessions_csv_a_directory":
        (study / "sessions.csv").mkdir()
        return study / "sessions.csv"
    raise AssertionError(case)


WRONG_TYPES = ["feedback_a_directory", "feedback_a_fifo", "session_a_fifo",
               "session_nested_200000_deep", "a_record_nested_200000_deep", "replay_a_file",
               "sessions_csv_a_directory"]


@pytest.mark.parametrize("case", WRONG_TYPES)
def test_a_path_of_the_wrong_type_is_one_line_everywhere(tmp_path, learner, finished, case,
                                                         capsys):
    study = tmp_path / "study"
    folder = _copy(finished, study)
    named = _wrong_type(case, folder, study)
    runs = {"replay": lambda: replay_main([str(folder)]),
            "aggregate": lambda: aggregate_main([str(study)])}
    if case == "replay_a_file":
        del runs["aggregate"]
    if case == "sessions_csv_a_directory":
        del runs["replay"]
    for run in runs.values():
        assert str(named) in _one_line_exit_2(run, capsys)
    if case not in ("replay_a_file", "sessions_csv_a_directory"):  # the server's start
        with pytest.raises(ConfigError) as caught:
            check_sessions(learner, study)
        assert str(named) in str(caught.value) and "\n" not in str(caught.value)


# --- 4. a study folder that cannot be written; 5. a study too large; 6. the id --------------


@pytest.fixture
def never_served(monkeypatch):
    """The server must stop before it plans the world or listens (today's code would not)."""
    import pipelines.study.serve as serve

    def stop(*arguments, **keywords):
        raise AssertionError("the study was planned or served")

    monkeypatch.setattr(serve, "build_learner", stop)
    monkeypatch.setattr(serve, "bind", stop)


def test_a_study_dir_that_cannot_be_written_stops_the_server(tmp_path, never_served, capsys):
    (tmp_path / "a-file").write_text("")
    arguments = ["experiment=study_smoke", f"paths.outputs={tmp_path}"]
    error = _one_line_exit_2(lambda: study_main([*arguments, f"study_dir={tmp_path / 'a-file'}"]),
                             capsys)
    assert error.startswith(f"error: study_dir: got '{tmp_path / 'a-file'}' (") and (
        "is a file, not a folder" in error)
    below = tmp_path / "a-file" / "study"
    assert "is a file" in _one_line_exit_2(lambda: study_main([*arguments,
                                                               f"study_dir={below}"]), capsys)
    with tmpfs(tmp_path / "read-only", "size=64k", "ro") as read_only:
        error = _one_line_exit_2(lambda: study_main([*arguments,
                                                     f"study_dir={read_only / 'study'}"]), capsys)
        assert "read-only file system" in error


@pytest.mark.parametrize(("overrides", "key"), [
    (["reward_space.n=100000000"], "reward_space.n"),
    (["belief=particles", "belief.n=1000000000"], "belief.n"),
    (["n_queries=10000000"], "n_queries"),
])
def test_a_study_too_large_for_the_machine_is_one_line_before_any_work(
        tmp_path, never_served, capsys, overrides, key):
    error = _one_line_exit_2(lambda: study_main([f"paths.outputs={tmp_path}",
                                                 f"study_dir={tmp_path / 'study'}", *overrides]),
                             capsys)
    assert error.startswith(f"error: {key}: the run would need about "), error
    assert not (tmp_path / "study").exists()


@pytest.mark.parametrize("overrides", [[], ["belief=particles"], ["env=lava_paper"],
                                       ["env=lava_paper", "belief=particles"],
                                       ["experiment=study_smoke"]])
def test_the_study_s_own_sizes_pass_the_estimate(tmp_path, overrides):
    from pipelines.framework import CONF_DIR
    from pipelines.framework.overrides import job_configs
    from pipelines.study import validate
    from pipelines.study.serve import check_size

    arguments = [f"paths.outputs={tmp_path}", *overrides]
    (cfg,) = job_configs(CONF_DIR, "study", arguments)
    check_size(validate(cfg), arguments)


@pytest.mark.parametrize("value", ["p1\n", "p1\r\n", "\np1", "p1 ", "p1/..", ""])
def test_a_participant_id_is_matched_whole(tmp_path, value):
    with pytest.raises(ConfigError, match=r"^got .*; allowed: 1 to 64 letters"):
        participant_id(value)
    config = study_config(tmp_path).model_dump(mode="json", by_alias=True)
    with pytest.raises(ConfigError, match=r"^participant: got "):
        check({**config, "participant": value}, Config)


def test_a_session_json_naming_a_participant_with_an_end_of_line_is_refused(tmp_path, finished,
                                                                           capsys):
    folder = _copy(finished, tmp_path / "study")
    description = json.loads((folder / SESSION_FILE).read_text())
    (folder / SESSION_FILE).write_text(json.dumps({**description, "participant": "p1\n"}))
    assert "participant: got 'p1\\n'" in _one_line_exit_2(lambda: replay_main([str(folder)]),
                                                          capsys)



@pytest.fixture(scope="module")
def path_learner(tmp_path_factory):
    return build_learner(study_config(tmp_path_factory.mktemp("out"), "pages.practice=true",
                                      "design.attention_checks=1"))


def _walked(path_learner, folder: Path) -> None:
    """A person's session with its practice question, an undone answer and a skip."""
    session = Session(path_learner, folder, "p1", "person")
    tab = session.open(None, False)
    session.answer(tab, session.pending.query_id, 0, None)  # practice: a comparison
    pending = session.pending
    if pending.query.kind in ("demonstration", "correction"):
        session.answer(tab, pending.query_id, None, list(pending.choices[1].walk))
    elif pending.query.kind == "ranking":
        session.answer(tab, pending.query_id, None, None, list(range(pending.query.n_choices)))
    else:
        session.answer(tab, pending.query_id, 0, None)
    session.undo(tab)
    session.skip(tab, session.pending.query_id, "skip")


@pytest.mark.parametrize(("damage", "message"), [
    ("skip_of_another_query", "events.jsonl): query: got a skipped"),
    ("practice_numbered_3", "feedback.jsonl:1: metadata.number: got 3; allowed: 0"),
    ("unknown_status", "feedback.jsonl:1: metadata.status: got \"maybe\"; allowed: answered"),
    ("skip_twice", "events.jsonl: number: a query skipped twice"),
    ("skip_without_its_query", "a skip event without its number, kind and choice_features"),
])
def test_replay_refuses_skips_and_statuses_the_session_could_not_have_written(
        tmp_path, path_learner, damage, message, capsys):
    folder = tmp_path / "study" / "p1"
    _walked(path_learner, folder)
    events_path = folder / "events.jsonl"
    events = [json.loads(line) for line in events_path.read_text().splitlines()]
    lines = _lines(folder)
    (skip,) = [event for event in events if event["event"] == "skip"]
    if damage == "skip_of_another_query":
        skip["choice_features"][0][0] += 1.0
    elif damage == "practice_numbered_3":
        lines[0]["metadata"]["number"] = 3
    elif damage == "unknown_status":
        lines[0]["metadata"]["status"] = "maybe"
    elif damage == "skip_twice":
        events.append(dict(skip))
    else:
        del skip["choice_features"]
    _write_lines(folder, lines)
    events_path.write_text("".join(json.dumps(event) + "\n" for event in events))
    with pytest.raises(SystemExit) as stopped:
        replay_main([str(folder)])
    assert stopped.value.code == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith("error: ") and message in error and "\n" not in error, error


def test_a_walked_session_replays_to_its_live_posterior(tmp_path, path_learner):
    folder = tmp_path / "study" / "p1"
    _walked(path_learner, folder)
    live = Session(path_learner, folder, "p1", "person")
    replay_main([str(folder)])
    posterior = np.load(folder / "replay" / "posterior.npz")
    assert np.array_equal(posterior["probabilities"], live.belief.probabilities)
