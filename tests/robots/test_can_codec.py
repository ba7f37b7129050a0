import can
import numpy as np
import pytest

from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand import can_codec as codec


@pytest.mark.parametrize("register", list(codec.REGISTERS.values()), ids=lambda r: r.name)
def test_sdo_read_round_trip(register):
    value = -123456 if register.fmt == "i" else 0xBEEF
    request = codec.decode_sdo_request(codec.sdo_read(7, register))
    assert request == codec.SdoRequest(7, register.index, register.subindex, None)
    response = codec.sdo_read_response(7, register, value)
    assert response.arbitration_id == 0x580 + 7 and len(response.data) == 8
    assert codec.decode_sdo_response(response, 7, register) == value


@pytest.mark.parametrize("register", [codec.CONTROLWORD, codec.TARGET_POSITION], ids=lambda r: r.name)
def test_sdo_write_round_trip(register):
    value = codec.CONTROL_ENABLE if register is codec.CONTROLWORD else codec.encode_position(-1.25)
    msg = codec.sdo_write(3, register, value)
    assert msg.arbitration_id == 0x603 and msg.data[0] == (0x2B if register.size == 2 else 0x23)
    request = codec.decode_sdo_request(msg)
    assert codec.unpack(register, request.data) == value
    assert codec.decode_sdo_response(codec.sdo_write_response(3, register), 3, register) == 0


def test_sdo_response_for_another_node_or_register_is_ignored():
    response = codec.sdo_read_response(2, codec.STATUSWORD, 4)
    assert codec.decode_sdo_response(response, 3, codec.STATUSWORD) is None
    assert codec.decode_sdo_response(response, 2, codec.ERROR_CODE) is None
    assert codec.decode_sdo_response(codec.tpdo_actual(2, 0.0, 0), 2, codec.STATUSWORD) is None
    assert codec.decode_sdo_response(can.Message(is_error_frame=True), 2, codec.STATUSWORD) is None


def test_sdo_abort_raises_with_its_code():
    abort = codec.sdo_abort(5, codec.STATUSWORD.index, 0, codec.ABORT_READ_ONLY)
    with pytest.raises(codec.SdoAbortError) as info:
        codec.decode_sdo_response(abort, 5, codec.STATUSWORD)
    assert info.value.code == codec.ABORT_READ_ONLY and info.value.node == 5


def test_process_data_round_trips():
    assert codec.decode_rpdo_target(codec.rpdo_target(4, 0.123456)) == (4, pytest.approx(0.123456))
    node, position, status = codec.decode_tpdo_actual(codec.tpdo_actual(9, -0.5, codec.STATUS_ENABLED))
    assert (node, status) == (9, codec.STATUS_ENABLED) and position == pytest.approx(-0.5)
    assert codec.decode_emcy(codec.emcy(6, 0x2310)) == (6, 0x2310)
    assert codec.is_sync(codec.sync()) and not codec.is_sync(codec.emcy(1, 1))
    # SYNC (0x080) is not an emergency of node 0, and an RPDO is not a TPDO.
    assert codec.decode_emcy(codec.sync()) is None
    assert codec.decode_tpdo_actual(codec.rpdo_target(4, 0.1)) is None


def test_positions_are_quantised_to_micro_radians():
    for rad in np.linspace(-3.0, 3.0, 7):
        assert codec.decode_position(codec.encode_position(rad)) == pytest.approx(rad, abs=5e-7)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), 1e6])
def test_garbage_positions_never_become_frames(bad):
    with pytest.raises(ValueError):
        codec.rpdo_target(1, bad)


def test_node_ids_outside_canopen_range_are_refused():
    for node in (0, 128):
        with pytest.raises(ValueError, match="node id"):
            codec.sdo_read(node, codec.STATUSWORD)
