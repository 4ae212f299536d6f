"""`manipla agents certs` and the system file's zenoh.tls section: checked, with the field named."""

import json
import stat

import pytest
import yaml
from cryptography import x509
from cryptography.hazmat.primitives import serialization
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from manipla.agents.launcher import SystemFileError, load_system
from manipla.cli import main

AGENT = {"name": "mp", "role": "MP", "kernel": "manipla.agents.kernels:supervisor", "args": {"watch": []}}
TLS = {"ca": "certs/ca.pem", "certificate": "certs/{group}.pem", "key": "certs/{group}.key"}


def certs(capsys, *argv) -> tuple[int, str, str]:
    code = main(["agents", "certs", *argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def load(path):
    return x509.load_pem_x509_certificate(path.read_bytes())


def test_certs_makes_a_ca_and_group_certificates_that_verify(capsys, tmp_path):
    folder = tmp_path / "certs"
    code, out, _ = certs(capsys, "--out", str(folder), "--group", "mp", "--group", "cell", "--days", "30", "--json")
    summary = json.loads(out)
    assert code == 0 and summary["ca"]["created"] and [g["name"] for g in summary["groups"]] == ["mp", "cell"]
    ca = load(folder / "ca.pem")
    for name in ("mp", "cell"):
        certificate = load(folder / f"{name}.pem")
        certificate.verify_directly_issued_by(ca)  # raises unless the CA signed it
        assert certificate.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value == name
        usages = certificate.extensions.get_extension_for_class(x509.ExtendedKeyUsage).value
        assert {ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH} <= set(usages)
        assert 29 <= (certificate.not_valid_after_utc - certificate.not_valid_before_utc).days <= 31
        key = serialization.load_pem_private_key((folder / f"{name}.key").read_bytes(), password=None)
        assert key.public_key() == certificate.public_key()
        assert stat.S_IMODE((folder / f"{name}.key").stat().st_mode) == 0o600
    assert stat.S_IMODE((folder / "ca.key").stat().st_mode) == 0o600
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]  # no temporary file left behind


def test_an_existing_ca_is_kept_and_signs_new_groups_unless_a_new_one_is_asked_for(capsys, tmp_path):
    folder = tmp_path / "certs"
    assert certs(capsys, "--out", str(folder), "--group", "mp")[0] == 0
    first = (folder / "ca.pem").read_bytes()
    code, out, _ = certs(capsys, "--out", str(folder), "--group", "ui", "--json")
    assert code == 0 and not json.loads(out)["ca"]["created"] and (folder / "ca.pem").read_bytes() == first
    load(folder / "ui.pem").verify_directly_issued_by(load(folder / "ca.pem"))
    assert certs(capsys, "--out", str(folder), "--group", "ui", "--new-ca")[0] == 0
    assert (folder / "ca.pem").read_bytes() != first
    (folder / "ca.key").write_text("not a key")
    code, _, err = certs(capsys, "--out", str(folder), "--group", "mp")
    assert code == 2 and err.startswith("error: --out: the CA in") and "--new-ca" in err


@pytest.mark.parametrize(
    "argv, says",
    [
        (["--group", "a b"], "error: --group: 'a b' must be letters, digits"),
        (["--group", "mp", "--group", "mp"], "error: --group: 'mp' is given more than once"),
        (["--group", "ca"], "error: --group: 'ca' names the CA's own files"),
        ([], "error: --group: name at least one agent group"),
        (["--group", "mp", "--days", "0"], "error: --days: 0 is not a whole number of days"),
    ],
)
def test_bad_certs_arguments_exit_2_naming_the_field(capsys, tmp_path, argv, says):
    code, out, err = certs(capsys, "--out", str(tmp_path / "certs"), *argv)
    assert code == 2 and err.startswith(says) and out == ""
    assert not (tmp_path / "certs" / "ca.key").exists()
    code, out, _ = certs(capsys, "--out", str(tmp_path / "certs"), *argv, "--json")
    assert code == 2 and json.loads(out)["error"]["message"].startswith(says.removeprefix("error: "))


def test_an_out_that_is_a_file_is_refused(capsys, tmp_path):
    (tmp_path / "taken").write_text("")
    code, _, err = certs(capsys, "--out", str(tmp_path / "taken"), "--group", "mp")
    assert code == 2 and err.startswith("error: --out:") and "is not a folder" in err


def system_file(tmp_path, zenoh, agents=(AGENT,)):
    path = tmp_path / "system.yaml"
    path.write_text(yaml.safe_dump({"agents": list(agents), "zenoh": zenoh}))
    return path


@pytest.fixture()
def with_ca(tmp_path, capsys):
    assert certs(capsys, "--out", str(tmp_path / "certs"), "--group", "mp")[0] == 0
    return tmp_path


@pytest.mark.parametrize(
    "zenoh, says",
    [
        ({"tls": {**TLS, "ca": "certs/none.pem"}}, "zenoh.tls.ca: .*none.pem: No such file"),
        ({"tls": {**TLS, "ca": "certs/mp.key"}}, "zenoh.tls.ca: .*mp.key is not a PEM certificate"),
        ({"tls": {"ca": "certs/ca.pem", "certificate": "certs/{group}.pem"}}, "zenoh.tls.key: missing"),
        ({"tls": {**TLS, "certificate": "certs/mp.pem"}}, r"zenoh.tls.certificate: 'certs/mp.pem' must name \{group\}"),
        ({"tls": {**TLS, "key": 7}}, "zenoh.tls.key: expected a path, got 7"),
        ({"tls": {**TLS, "password": "x"}}, r"zenoh.tls: unknown field\(s\) \['password'\]"),
        ({"tls": "certs"}, "zenoh.tls: expected a mapping"),
        ({"tls": TLS, "connect": ["tcp/10.0.0.5:7447"]}, "zenoh.connect: 'tcp/10.0.0.5:7447' is not a tls/HOST:PORT"),
        ({"tls": TLS, "listen": ["tcp/0.0.0.0:7447"]}, "zenoh.listen: 'tcp/0.0.0.0:7447' is not a tls/HOST:PORT"),
    ],
)
def test_bad_tls_settings_are_refused_naming_the_field(with_ca, zenoh, says):
    with pytest.raises(SystemFileError, match=f"^{says}"):
        load_system(system_file(with_ca, zenoh))


def test_tls_paths_are_relative_to_the_system_file_and_reserved_names_are_refused(with_ca, monkeypatch):
    monkeypatch.chdir("/")
    from manipla.agents.launcher import zenoh_settings

    path = system_file(with_ca, {"tls": TLS, "connect": ["tls/127.0.0.1:7447"], "mode": "client"})
    settings = zenoh_settings(load_system(path), path)
    assert settings.tls.files("mp") == (with_ca / "certs" / "mp.pem", with_ca / "certs" / "mp.key")
    settings.tls.check("mp")
    with pytest.raises(ValueError, match="zenoh.tls.certificate: .*ecp1.pem: No such file"):
        settings.tls.check("ecp1")  # checked when a session presents it
    router = {**AGENT, "name": "router"}
    with pytest.raises(
        SystemFileError, match=r"^agents\[0\]\.name: process group 'router': with zenoh.tls the name is the router's"
    ):
        load_system(system_file(with_ca, {"tls": TLS}, [router]))
