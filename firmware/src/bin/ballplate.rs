//! The rig's firmware: TIM3 at 1/T_s (20 Hz) samples the panel n = 50 times, calls the shared
//! `ControlLoop::tick` and writes the servo compare values; TIM2 generates the servo PWMs in
//! hardware. The set-point schedule advances with the control ticks (see `schedule`).
//! Each period's telemetry record is left in a one-record mailbox by the TIM3 handler and sent
//! on USART1 (PB6) by the idle loop, so sending never delays a control period.
#![no_std]
#![no_main]

use core::cell::RefCell;

use ballplate_control::ControlLoop;
use ballplate_control::telemetry::{FRAME_MAX, Record, encode_frame};
use ballplate_firmware::gains::LOOP_CONFIG;
use ballplate_firmware::panel::{Panel, Sample};
use ballplate_firmware::schedule::setpoint_at_tick;
use ballplate_firmware::servo::Servo;
use ballplate_firmware::telemetry_link::{BAUD, Usart1Registers};
use ballplate_firmware::{CONTROL_HZ, SAMPLES_PER_PERIOD, SYSCLK_HZ, timing};
use cortex_m::interrupt::Mutex;
use cortex_m::peripheral::DWT;
use cortex_m_rt::entry;
use panic_halt as _;
use stm32f4xx_hal::adc::Adc;
use stm32f4xx_hal::adc::config::{AdcConfig, Clock};
use stm32f4xx_hal::pac::{self, TIM3, interrupt};
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::rcc::Config;
use stm32f4xx_hal::timer::{CounterHz, Event, Flag};

/// Everything the control period touches. The `ControlLoop` holds its whole `LoopConfig`
/// (≈ 11 kB with the literal-MPC variant's room), so it lives here in .bss, never on a stack.
struct Rig {
    control: ControlLoop,
    panel: Panel,
    servo: Servo,
    timer: CounterHz<TIM3>,
    samples: [Sample; SAMPLES_PER_PERIOD],
    /// Control ticks since start, for the set-point schedule.
    k: u32,
    /// The last period's telemetry, until the idle loop takes it. A record the idle loop has
    /// not taken yet is overwritten (the tick numbers in the log show the gap).
    telemetry: Option<Record>,
}

static RIG: Mutex<RefCell<Option<Rig>>> = Mutex::new(RefCell::new(None));

#[entry]
fn main() -> ! {
    let dp = pac::Peripherals::take().unwrap();
    let mut cp = cortex_m::Peripherals::take().unwrap();

    // The DISCO board's 8 MHz crystal, PLL to 84 MHz; APB1 at its 42 MHz maximum (its timers
    // then run at 84 MHz), APB2 at 84 MHz.
    let mut rcc = dp.RCC.freeze(
        Config::hse(8.MHz())
            .sysclk(SYSCLK_HZ.Hz())
            .pclk1(42.MHz())
            .pclk2(84.MHz()),
    );

    cp.DCB.enable_trace();
    cp.DWT.enable_cycle_counter();

    let gpioa = dp.GPIOA.split(&mut rcc);
    let gpiob = dp.GPIOB.split(&mut rcc);

    // ADC clock 84 MHz / 4 = 21 MHz (the F401's ADC allows at most 36 MHz).
    let adc = Adc::new(
        dp.ADC1,
        true,
        AdcConfig::default().clock(Clock::Pclk2_div_4),
        &mut rcc,
    );
    let panel = Panel::new(adc, gpioa.pa2, gpioa.pa3, gpiob.pb0, gpiob.pb1, SYSCLK_HZ);

    // Level plate until the first tick.
    let level = ballplate_control::pwm::compare_values([0.0; 2], &LOOP_CONFIG.pwm);
    let servo = Servo::new(dp.TIM2, gpiob.pb10, gpioa.pa1, level, &mut rcc);

    // Telemetry out on USART1 TX = PB6 (AF7). PA2/PA3 (USART2) are panel pins (Table 1). The
    // handle only configures the peripheral; bytes go out through `Usart1Registers`.
    let _telemetry_tx: stm32f4xx_hal::serial::Tx<pac::USART1, u8> =
        dp.USART1.tx(gpiob.pb6, BAUD.bps(), &mut rcc).unwrap();

    let mut timer = dp.TIM3.counter_hz(&mut rcc);
    timer.start(CONTROL_HZ.Hz()).unwrap();
    timer.listen(Event::Update);

    cortex_m::interrupt::free(|cs| {
        RIG.borrow(cs).replace(Some(Rig {
            control: ControlLoop::new(LOOP_CONFIG),
            panel,
            servo,
            timer,
            samples: [[0.0; 2]; SAMPLES_PER_PERIOD],
            k: 0,
            telemetry: None,
        }));
    });

    // SAFETY: the handler's state is initialised above; unmasking cannot break a critical
    // section because none is active here.
    unsafe { cortex_m::peripheral::NVIC::unmask(pac::Interrupt::TIM3) };

    let mut frame = [0u8; FRAME_MAX];
    loop {
        cortex_m::asm::wfi();
        // The idle loop: TIM3 preempts it at any byte. Taking the record is a copy of 64 bytes
        // inside a short critical section; encoding and sending happen outside it.
        let record = cortex_m::interrupt::free(|cs| {
            RIG.borrow(cs)
                .borrow_mut()
                .as_mut()
                .and_then(|r| r.telemetry.take())
        });
        if let Some(record) = record {
            let len = encode_frame(&record, &mut frame);
            Usart1Registers.send(&frame[..len]);
        }
    }
}

/// One control period. It runs inside a critical section for its whole length (≈ 4 ms of
/// the 50 ms), which delays nothing: it is the only interrupt, and the PWM runs in hardware.
#[interrupt]
fn TIM3() {
    cortex_m::interrupt::free(|cs| {
        let mut rig = RIG.borrow(cs).borrow_mut();
        let Some(rig) = rig.as_mut() else { return };
        rig.timer.clear_flags(Flag::Update);
        let period_start = DWT::cycle_count();

        rig.panel.sample_period(&mut rig.samples);
        let setpoint = setpoint_at_tick(rig.k);

        let tick_start = DWT::cycle_count();
        let out = rig.control.tick(&rig.samples, setpoint);
        let tick_end = DWT::cycle_count();
        timing::TICK.record(tick_start, tick_end);
        rig.telemetry = Some(Record {
            tick: rig.k,
            ts: LOOP_CONFIG.model.ts,
            setpoint,
            output: out,
            cycles: tick_end.wrapping_sub(tick_start),
        });

        rig.servo.set_compare(out.compare);
        rig.k = rig.k.saturating_add(1);
        timing::PERIOD.record(period_start, DWT::cycle_count());
    });
}
