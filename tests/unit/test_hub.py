"""push_dataset with a recorded (never a real) Hub client; every failure is one WeakLFDError line."""

from __future__ import annotations

import http.server as http_server
import importlib
import importlib.util
import json
import threading

import huggingface_hub
import pytest
from fakes import build_fake
from huggingface_hub.errors import HfHubHTTPError, OfflineModeIsEnabled

from weaklfd.cli import main
from weaklfd.errors import DatasetError, WeakLFDError
from weaklfd.hub import push_dataset

http = next(importlib.import_module(m) for m in ("httpx2", "httpx") if importlib.util.find_spec(m))


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return build_fake(tmp_path_factory.mktemp("push") / "weak-label-lfd", tasks=("dabbing",))


@pytest.fixture
def calls(monkeypatch):
    """Replace the Hub client's network methods by recorders."""
    recorded = []

    def create_repo(self, repo_id, **kwargs):
        recorded.append(("create_repo", repo_id, kwargs, self.token))
        return huggingface_hub.RepoUrl(f"https://huggingface.co/datasets/{repo_id}")

    def upload_folder(self, **kwargs):
        recorded.append(("upload_folder", kwargs["repo_id"], kwargs, self.token))

    monkeypatch.setattr(huggingface_hub.HfApi, "create_repo", create_repo)
    monkeypatch.setattr(huggingface_hub.HfApi, "upload_folder", upload_folder)
    return recorded


def _fail_with(monkeypatch, error: BaseException) -> None:
    def create_repo(self, repo_id, **kwargs):
        raise error

    monkeypatch.setattr(huggingface_hub.HfApi, "create_repo", create_repo)
    monkeypatch.setattr(huggingface_hub.HfApi, "upload_folder", lambda self, **kw: pytest.fail("uploaded"))


def test_push_creates_the_repo_and_uploads_the_folder(folder, calls):
    url = push_dataset(folder, "me/weak-label-lfd", token="hf_test", private=True)
    assert url == "https://huggingface.co/datasets/me/weak-label-lfd"
    (create, upload) = calls
    kwargs = {"repo_type": "dataset", "exist_ok": True, "private": True}
    assert create == ("create_repo", "me/weak-label-lfd", kwargs, "hf_test")
    assert upload[0:2] == ("upload_folder", "me/weak-label-lfd")
    assert upload[2] == {"folder_path": str(folder), "repo_id": "me/weak-label-lfd", "repo_type": "dataset"}


def test_an_invalid_folder_is_not_pushed(tmp_path, calls):
    with pytest.raises(DatasetError, match="no such dataset folder"):
        push_dataset(tmp_path / "nothing", "me/x", token="hf_test")
    assert calls == []


def test_a_missing_token_is_one_line(folder, calls, monkeypatch):
    monkeypatch.setattr(huggingface_hub, "get_token", lambda: None)
    with pytest.raises(WeakLFDError, match=r"no Hugging Face token .*set HF_TOKEN or run `hf auth login`"):
        push_dataset(folder, "me/x")
    assert calls == []


def _http_error(status: int) -> HfHubHTTPError:
    request = http.Request("POST", "https://huggingface.co/api/repos/create")
    response = http.Response(status, request=request)
    return HfHubHTTPError("403 Forbidden: you cannot\nwrite to this namespace", response=response)


@pytest.mark.parametrize(
    "error, match",
    [
        (_http_error(403), r"the Hugging Face Hub refused pushing me/x \(HTTP 403\): 403 Forbidden: you cannot write"),
        (http.ConnectError("[Errno -3] Temporary failure in name resolution"), "cannot reach the Hugging Face Hub: "),
        (ConnectionError("Network is unreachable"), "cannot reach the Hugging Face Hub: Network is unreachable"),
        (OfflineModeIsEnabled("offline mode is enabled"), "cannot reach the Hugging Face Hub: offline mode"),
    ],
)
def test_network_and_http_failures_are_one_line(folder, monkeypatch, error, match):
    _fail_with(monkeypatch, error)
    with pytest.raises(WeakLFDError, match=match) as info:
        push_dataset(folder, "me/x", token="hf_test")
    assert "\n" not in str(info.value) and "check the network" in str(info.value)


def test_cli_push(folder, calls, monkeypatch, capsys):
    assert main(["data", "push", str(folder), "--repo-id", "me/weak-label-lfd", "--token", "hf_test"]) == 0
    assert "https://huggingface.co/datasets/me/weak-label-lfd" in capsys.readouterr().out
    _fail_with(monkeypatch, ConnectionError("Network is unreachable"))
    assert main(["data", "push", str(folder), "--repo-id", "me/x", "--token", "hf_test"]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith("weaklfd: error: cannot reach the Hugging Face Hub: Network is unreachable")
    assert len(captured.err.strip().splitlines()) == 1 and captured.out == ""
    assert main(["data", "push", str(folder)]) == 2  # --repo-id is required: a usage error
    assert "--repo-id" in capsys.readouterr().err


class _EchoingHub(http_server.BaseHTTPRequestHandler):
    """A Hub that refuses every request and echoes the request's Authorization header in its answer."""

    def _refuse(self):
        body = json.dumps({"error": f"bad credentials: {self.headers.get('Authorization')}"}).encode()
        self.send_response(401)
        self.send_header("Content-Type", "application/json")
        self.send_header("X-Error-Message", f"bad credentials {self.headers.get('Authorization')}")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    do_GET = do_POST = do_PUT = do_HEAD = _refuse

    def log_message(self, *args):
        pass


@pytest.fixture
def echoing_hub(monkeypatch):
    server = http_server.ThreadingHTTPServer(("127.0.0.1", 0), _EchoingHub)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    endpoint = f"http://127.0.0.1:{server.server_address[1]}"
    monkeypatch.setattr(huggingface_hub.constants, "ENDPOINT", endpoint)
    monkeypatch.setenv("HF_ENDPOINT", endpoint)
    monkeypatch.setattr(huggingface_hub.constants, "HF_HUB_OFFLINE", False)  # the tests run offline; this server is local
    monkeypatch.delenv("HF_HUB_OFFLINE", raising=False)
    yield endpoint
    server.shutdown()


@pytest.mark.parametrize("how", ["HF_TOKEN", "--token"])
def test_data_push_never_prints_the_token_a_server_echoes(folder, echoing_hub, monkeypatch, capsys, how):
    secret = "hf_SECRETsecret1234567890"
    if how == "HF_TOKEN":
        monkeypatch.setenv("HF_TOKEN", secret)
        extra = []
    else:
        monkeypatch.delenv("HF_TOKEN", raising=False)
        extra = ["--token", secret]
    code = main(["data", "push", str(folder), "--repo-id", "me/x", *extra])
    captured = capsys.readouterr()
    assert code == 2
    assert "weaklfd: error:" in captured.err and "***" in captured.err  # the echo arrived, blanked
    assert secret not in captured.err + captured.out
