import java.io.ByteArrayOutputStream;
import java.io.DataInput;
import java.io.DataOutputStream;
import java.io.EOFException;
import java.io.IOException;
import java.lang.reflect.Field;
import java.lang.reflect.Modifier;
import java.util.ArrayList;
import java.util.Arrays;
import java.util.List;
import java.util.Map;
import java.util.TreeMap;

import lcm.lcm.LCMDataInputStream;
import lcm.lcm.LCMEncodable;
import lcm.logging.Log;
import lcm.spy.LCMTypeDatabase;

/**
 * Checks that lcm-spy can decode every channel of an LCM log: finds each message's type by its
 * fingerprint exactly as lcm-spy does (lcm.spy.LCMTypeDatabase, which scans the class path for
 * classes with an LCM_FINGERPRINT), decodes every message with the type's DataInput constructor
 * as lcm-spy does, and encodes it again, which must give back the logged bytes.
 *
 * <p>Usage: {@code java -cp lcm.jar:bldc_lcm_types.jar:this.jar LcmLogTypesCheck LOG
 * [--require CHANNEL]...}. Prints one line per channel; exits 0 when every channel decoded and
 * every required channel is in the log, 1 naming each channel that failed, 2 on bad usage or an
 * unreadable log.
 */
public final class LcmLogTypesCheck {
  /** The udpm provider's own start-up packet, which lcm-logger records; not a message type. */
  private static final String LCM_SELF_TEST = "LCM_SELF_TEST";
  private static final int FIELDS_SHOWN = 5;

  private static final class ChannelResult {
    long fingerprint;
    Class<?> cls;
    int messages;
    int decoded;
    String firstError;
    String firstFields;
  }

  public static void main(String[] args) {
    String logPath = null;
    List<String> required = new ArrayList<>();
    for (int i = 0; i < args.length; i++) {
      if (args[i].equals("--require") && i + 1 < args.length) {
        required.add(args[++i]);
      } else if (logPath == null && !args[i].startsWith("--")) {
        logPath = args[i];
      } else {
        System.err.println("usage: LcmLogTypesCheck LOG [--require CHANNEL]...");
        System.exit(2);
      }
    }
    if (logPath == null) {
      System.err.println("usage: LcmLogTypesCheck LOG [--require CHANNEL]...");
      System.exit(2);
    }

    LCMTypeDatabase types = new LCMTypeDatabase();
    Map<String, ChannelResult> channels = new TreeMap<>();
    try {
      Log log = new Log(logPath, "r");
      while (true) {
        Log.Event event;
        try {
          event = log.readNext();
        } catch (EOFException end) {
          break;
        }
        check(types, channels, event);
      }
      log.close();
    } catch (IOException e) {
      System.err.println("LcmLogTypesCheck: cannot read " + logPath + ": " + e);
      System.exit(2);
    }

    List<String> failed = new ArrayList<>();
    for (Map.Entry<String, ChannelResult> entry : channels.entrySet()) {
      String channel = entry.getKey();
      ChannelResult r = entry.getValue();
      if (channel.equals(LCM_SELF_TEST)) {
        System.out.printf("ignored %-26s LCM's own self-test packet%n", channel);
        continue;
      }
      if (r.cls == null) {
        System.out.printf("FAIL    %-26s no type on the class path has fingerprint 0x%016x"
            + " (%d messages)%n", channel, r.fingerprint, r.messages);
        failed.add(channel);
      } else if (r.decoded != r.messages) {
        System.out.printf("FAIL    %-26s %s: %d of %d messages decoded; first error: %s%n",
            channel, r.cls.getName(), r.decoded, r.messages, r.firstError);
        failed.add(channel);
      } else {
        System.out.printf("ok      %-26s %-28s %5d messages decoded  {%s}%n", channel,
            r.cls.getName(), r.messages, r.firstFields);
      }
    }
    for (String channel : required) {
      if (!channels.containsKey(channel)) {
        System.out.printf("FAIL    %-26s required, but not in the log%n", channel);
        failed.add(channel);
      }
    }
    if (!failed.isEmpty()) {
      System.out.println("FAILED channels: " + String.join(", ", failed));
      System.exit(1);
    }
    System.out.printf("all %d channels of %s decoded%n",
        channels.size() - (channels.containsKey(LCM_SELF_TEST) ? 1 : 0), logPath);
  }

  /** Decodes one logged message as lcm-spy's MySubscriber does, and re-encodes it. */
  private static void check(LCMTypeDatabase types, Map<String, ChannelResult> channels,
                            Log.Event event) {
    ChannelResult r = channels.get(event.channel);
    long fingerprint = -1;
    if (event.data.length >= 8) {
      try {
        fingerprint = new LCMDataInputStream(event.data).readLong();
      } catch (IOException e) {
        throw new IllegalStateException(e);  // 8 bytes are there: cannot happen
      }
    }
    if (r == null) {
      r = new ChannelResult();
      r.fingerprint = fingerprint;
      r.cls = types.getClassByFingerprint(fingerprint);
      channels.put(event.channel, r);
    }
    ++r.messages;
    if (r.cls == null) return;
    try {
      if (fingerprint != r.fingerprint) {
        throw new IOException(String.format("fingerprint changed to 0x%016x", fingerprint));
      }
      Object message = r.cls.getConstructor(DataInput.class)
                           .newInstance(new LCMDataInputStream(event.data));
      ByteArrayOutputStream bytes = new ByteArrayOutputStream();
      ((LCMEncodable) message).encode(new DataOutputStream(bytes));
      if (!Arrays.equals(bytes.toByteArray(), event.data)) {
        throw new IOException("re-encoding does not give back the logged bytes");
      }
      if (r.firstFields == null) r.firstFields = scalarFields(message);
      ++r.decoded;
    } catch (Exception e) {
      if (r.firstError == null) {
        r.firstError = e.getCause() != null ? e.getCause().toString() : e.toString();
      }
    }
  }

  /** The first scalar fields of a decoded message, as "name=value, ...". */
  private static String scalarFields(Object message) throws IllegalAccessException {
    List<String> shown = new ArrayList<>();
    for (Field f : message.getClass().getFields()) {
      if (Modifier.isStatic(f.getModifiers()) || f.getType().isArray()) continue;
      shown.add(f.getName() + "=" + f.get(message));
      if (shown.size() == FIELDS_SHOWN) break;
    }
    return String.join(", ", shown);
  }
}
